//! Offline reports of a model against a reference, as the seed paper presents them: the
//! statistics table (its Tables 4 and 6) and time plots (its Figures 11 and 12).
//!
//! `plot` and `table` are pure functions of the series they are given; `reference` reads
//! OpenSim's reference CSV and `validation` assembles the paper's table and figures from the
//! models' outputs for the `validate` command.

mod comparison_table;
mod plot;
mod reference;
mod validation;

pub use comparison_table::{
    compare_rows, comparison_table, format_table, ComparedRow, ComparisonError, TableRow,
};
pub use plot::{
    plot_muscle_torques, plot_net_moment, plot_time_panels, AxisPanel, Panel, PlotError, Series,
};
pub use reference::OpenSimReference;
pub use validation::{muscles_plot_path, PaperValidation};
