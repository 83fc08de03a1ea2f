//! The interactive explorer.

use crate::error::Error;
use crate::study::Study;

pub struct TuiOptions {
    pub no_color: bool,
    pub source: String,
}

pub fn run(study: Study, options: TuiOptions) -> Result<(), Error> {
    let _ = (study, options);
    Err(Error::internal("the explorer is being merged"))
}
