//! The fleet crate's tests: the dispatcher's book-keeping, the floor plan and the traffic rule.

mod dispatch;
