//! The traffic rule: the earlier claim on a narrow passage wins; the other robot waits.
