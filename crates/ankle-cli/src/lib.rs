//! The parts of the CLI other front ends reuse: model selection, `reproduce` (the Python
//! package calls it for `python -m ankle reproduce`) and the table files (CSV and OpenSim
//! Storage read and written as the CLI does, for `ankle.read_table` and `SimulationResult.save`).

use std::path::PathBuf;

use ankle_core::{AnkleError, Model};

pub mod io_csv;
pub mod io_sto;
pub mod output;
pub mod reproduce;
pub mod tables;

/// Which model a command runs on.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ModelArgs {
    /// Model file; the embedded default model when omitted.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Use the mirror image (left foot).
    #[arg(long)]
    pub left: bool,
}

impl ModelArgs {
    pub fn load(&self) -> Result<Model, AnkleError> {
        let m = match &self.model {
            Some(p) => Model::from_file(p)?,
            None => Model::default_model(),
        };
        if self.left && m.side == ankle_core::spec::Side::Right {
            m.mirrored()
        } else {
            Ok(m)
        }
    }
}
