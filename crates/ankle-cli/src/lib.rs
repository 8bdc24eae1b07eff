//! The parts of the CLI other front ends reuse: model selection, `reproduce` (the Python
//! package calls it for `python -m ankle reproduce`) and the table files (CSV and OpenSim
//! Storage read and written as the CLI does, for `ankle.read_table` and `SimulationResult.save`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use ankle_core::text::DEFAULT_MAX_INPUT_BYTES;
use ankle_core::{AnkleError, Model};

pub mod io_csv;
pub mod io_sto;
pub mod output;
pub mod reproduce;
pub mod tables;
pub mod view;

/// The largest input file the commands read (`--max-input-mb`); one value per process.
static MAX_INPUT_BYTES: AtomicU64 = AtomicU64::new(DEFAULT_MAX_INPUT_BYTES);

/// The largest input file this process reads (default
/// [`ankle_core::text::DEFAULT_MAX_INPUT_BYTES`]).
pub fn max_input_bytes() -> u64 {
    MAX_INPUT_BYTES.load(Ordering::Relaxed)
}

/// Set the largest input file (the CLI's `--max-input-mb`).
pub fn set_max_input_bytes(bytes: u64) {
    MAX_INPUT_BYTES.store(bytes, Ordering::Relaxed);
}

/// The UTF-8 text of an input file (at most [`max_input_bytes`], byte-order mark dropped).
pub fn read_input(path: &std::path::Path) -> Result<String, String> {
    ankle_core::text::read_text(path, max_input_bytes()).map_err(|e| e.to_string())
}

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
            Some(p) => Model::from_file_limited(p, max_input_bytes())?,
            None => Model::default_model(),
        };
        if self.left && m.side == ankle_core::spec::Side::Right {
            m.mirrored()
        } else {
            Ok(m)
        }
    }
}
