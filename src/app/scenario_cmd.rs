//! `railimpact scenario`: print the complete (default or given) scenario as TOML.

use crate::Scenario;
use anyhow::Result;
use std::path::Path;

/// The complete scenario at `path` (or the built-in default) as TOML, with a header comment.
pub fn render(path: Option<&Path>) -> Result<String> {
    let scenario = Scenario::load_or_default(path)?;
    let origin = path.map_or(
        "the built-in default (Yang & Thompson, Table 1)".to_string(),
        |p| p.display().to_string(),
    );
    Ok(format!(
        "# railimpact scenario: {origin}\n# All values in SI units; see README.md for each key.\n\n{}",
        scenario.to_toml_string()
    ))
}
