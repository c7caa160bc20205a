//! Integration tests of ferrobot-plan: one binary, modules per area.

mod benchmark_log;
mod graph_search;
mod grid_search;
mod ompl_bench;
mod omplapp;
mod sampling;
mod trajectory;
