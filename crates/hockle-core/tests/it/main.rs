//! The physics tests of hockle-core in one binary (one link instead of one per file).

mod adaptive;
mod analytic;
mod contact;
mod coupling;
mod dynamics;
mod equilibrium;
mod floor;
mod linear_solvers;
mod loads_ends;
mod quasi_static;
mod scene_toml;
mod solver_jacobian;
mod stress;
mod thermal;
mod topology;
mod user_scenes;
