//! The dispatcher: exactly-once hand-out, re-queue on loss, matching by cost.
