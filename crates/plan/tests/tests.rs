//! Integration tests of ferrobot-plan: one binary, modules per area.

mod graph_search;
mod grid_search;
mod sampling;
mod trajectory;
