//! The tests of the hockle application (command line, renderer, viewer, figures, studies)
//! in one binary.

mod architecture;
mod bench_quick;
mod cli_args;
mod cli_equilibrium;
mod cli_exit;
mod cli_sim;
mod demo;
mod figure;
mod render;
mod render_color;
mod render_headless;
mod render_support;
mod sampling;
mod ui_equilibria;
mod ui_honest;
mod ui_kittest;
mod ui_logic;
mod ui_plots;
mod view_window;
