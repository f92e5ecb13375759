//! The case records of a sweep directory (`results/case-NNNNNN.json`) and the table they make
//! (`sweep.csv`).
//!
//! A record holds one case's rows of sweep.csv as text, so the table is the records
//! concatenated in case order whatever process wrote them, and a SHA-256 checksum of its
//! content: a record edited by hand is refused by name ([`SweepDirError::EditedRecord`]),
//! since its numbers can neither be trusted nor silently replaced.

use super::manifest::{
    Manifest, RESULTS_DIR, SweepDirError, TABLE, read_json, record_path, write_json,
};
use super::run::{CaseOutcome, FIGURE_COLUMNS};
use super::{Sweep, value_text};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `status` of a case that ran to the end.
pub const STATUS_OK: &str = "ok";
/// `status` of a case that failed (its `message` says why).
pub const STATUS_ERROR: &str = "error";

/// `results/case-NNNNNN.json`: one case's rows of sweep.csv.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The sweep's fingerprint ([`Sweep::fingerprint`]).
    pub fingerprint: String,
    /// The case index.
    pub case: usize,
    /// [`STATUS_OK`] or [`STATUS_ERROR`].
    pub status: String,
    /// Why the case failed; empty when it succeeded.
    pub message: String,
    /// Wall time of the case, s.
    pub wall_s: f64,
    /// The case's rows of sweep.csv (one per model), as text.
    pub rows: Vec<Vec<String>>,
    /// SHA-256 (hex) of the fingerprint, case, status, message and rows ([`Record::checksum_of`]).
    pub checksum: String,
}

/// Shortest round-trip text of a number (what summary.json holds, too).
fn num(x: f64) -> String {
    format!("{x}")
}

impl Record {
    /// The checksum of a record's content: SHA-256 of the JSON text of (fingerprint, case,
    /// status, message, rows), all strings and integers, so it survives the JSON round trip
    /// exactly (`wall_s` is left out: its number is in the rows' text).
    pub fn checksum_of(&self) -> String {
        let body = (
            &self.fingerprint,
            self.case,
            &self.status,
            &self.message,
            &self.rows,
        );
        let text = serde_json::to_string(&body).unwrap_or_default();
        Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// Whether the case ran to the end.
    pub fn is_ok(&self) -> bool {
        self.status == STATUS_OK
    }

    /// The record of a finished case of `sweep` (fingerprint `fingerprint`): one row per
    /// model, [`header`]'s columns, the figures in shortest round-trip text; a failed case has
    /// empty figures and its message in every row.
    pub fn of(sweep: &Sweep, fingerprint: &str, outcome: &CaseOutcome) -> Self {
        let case = &sweep.cases[outcome.index];
        let prefix: Vec<String> = std::iter::once(case.index.to_string())
            .chain(case.values.iter().map(value_text))
            .collect();
        let wall = num(outcome.wall_s);
        let (status, message, rows) = match &outcome.result {
            Ok(figures) => {
                let rows = figures
                    .iter()
                    .map(|f| {
                        let mut row = prefix.clone();
                        row.push(f.model.name().to_string());
                        row.extend(f.column_values().map(|v| v.map_or(String::new(), num)));
                        row.extend([STATUS_OK.to_string(), String::new(), wall.clone()]);
                        row
                    })
                    .collect();
                (STATUS_OK, String::new(), rows)
            }
            Err(error) => {
                let message = error.to_string();
                let rows = sweep
                    .models
                    .iter()
                    .map(|m| {
                        let mut row = prefix.clone();
                        row.push(m.name().to_string());
                        row.extend(FIGURE_COLUMNS.iter().map(|_| String::new()));
                        row.extend([STATUS_ERROR.to_string(), message.clone(), wall.clone()]);
                        row
                    })
                    .collect();
                (STATUS_ERROR, message, rows)
            }
        };
        let mut record = Self {
            fingerprint: fingerprint.to_string(),
            case: outcome.index,
            status: status.to_string(),
            message,
            wall_s: outcome.wall_s,
            rows,
            checksum: String::new(),
        };
        record.checksum = record.checksum_of();
        record
    }

    /// Write the record to `dir/results/case-NNNNNN.json`, atomically.
    pub fn write(&self, dir: &Path) -> Result<(), SweepDirError> {
        write_json(&record_path(dir, self.case), self)
    }
}

/// The records in `dir/results` of the sweep `fingerprint`, by case. A record of another
/// sweep, or one edited after it was written, is refused naming its file.
pub fn read_records(
    dir: &Path,
    fingerprint: &str,
) -> Result<BTreeMap<usize, Record>, SweepDirError> {
    let results = dir.join(RESULTS_DIR);
    let list_err = |source| SweepDirError::List {
        path: results.clone(),
        source,
    };
    let mut out = BTreeMap::new();
    let entries = match std::fs::read_dir(&results) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(list_err(e)),
    };
    for entry in entries {
        let path = entry.map_err(list_err)?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !(name.starts_with("case-") && name.ends_with(".json")) {
            continue;
        }
        // A record removed since the listing is a case without a record.
        if let Some(r) = read_record(&path, fingerprint)? {
            out.insert(r.case, r);
        }
    }
    Ok(out)
}

/// One record file, checked against the sweep's fingerprint and its own checksum (`None`
/// when the file does not exist).
fn read_record(path: &Path, fingerprint: &str) -> Result<Option<Record>, SweepDirError> {
    let Some(r) = read_json::<Record>(path, |path, source| SweepDirError::NotRecord {
        path,
        source,
    })?
    else {
        return Ok(None);
    };
    let path = path.to_path_buf();
    if r.fingerprint != fingerprint {
        return Err(SweepDirError::ForeignRecord {
            path,
            found: r.fingerprint,
            expected: fingerprint.to_string(),
        });
    }
    if r.checksum_of() != r.checksum {
        return Err(SweepDirError::EditedRecord { path, case: r.case });
    }
    Ok(Some(r))
}

/// The records of `manifest`'s shard in `dir`, every case of the shard present (else
/// [`SweepDirError::MissingRecord`] names the first missing one).
pub fn shard_records(
    dir: &Path,
    manifest: &Manifest,
) -> Result<BTreeMap<usize, Record>, SweepDirError> {
    let mut records = read_records(dir, &manifest.fingerprint)?;
    records.retain(|&i, _| manifest.holds(i));
    if let Some(case) = manifest
        .shard_cases()
        .into_iter()
        .find(|i| !records.contains_key(i))
    {
        return Err(SweepDirError::MissingRecord {
            dir: dir.to_path_buf(),
            case,
        });
    }
    Ok(records)
}

/// The header of sweep.csv: `case`, the axis keys, `model`, [`FIGURE_COLUMNS`], `status`,
/// `message`, `wall_s`.
pub fn header(axes: &[String]) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(axes.iter().cloned());
    h.push("model".into());
    h.extend(FIGURE_COLUMNS.iter().map(|c| c.to_string()));
    h.extend(["status", "message", "wall_s"].map(String::from));
    h
}

/// Write `dir/sweep.csv` (atomically): [`header`], then the records' rows in case order.
/// Returns its path.
pub fn write_table(
    dir: &Path,
    axes: &[String],
    records: &BTreeMap<usize, Record>,
) -> Result<PathBuf, SweepDirError> {
    let path = dir.join(TABLE);
    crate::atomic::write_atomic(&path, |out| {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(header(axes))?;
        for r in records.values() {
            for row in &r.rows {
                w.write_record(row)?;
            }
        }
        w.flush()?;
        Ok(())
    })
    .map_err(|cause| SweepDirError::Write {
        path: path.clone(),
        cause,
    })?;
    Ok(path)
}

/// Sweeps, outcomes and directories for the tests of the sweep directory modules.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::interaction::RunMetrics;
    use crate::simulation::ContactModel;
    use crate::sweep::manifest::Shard;
    use crate::sweep::run::{CaseError, ModelFigures};

    /// A speed sweep over `speeds_m_s`, both models, on the default scenario.
    pub(crate) fn speed_sweep(speeds_m_s: &[f64]) -> Sweep {
        let values: Vec<String> = speeds_m_s.iter().map(|v| format!("{v:?}")).collect();
        let text = format!(
            "[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [{}]\n",
            values.join(", ")
        );
        Sweep::from_toml_str(&text, Path::new("speeds.toml")).unwrap()
    }

    /// A case outcome: figures that differ per case and model, or (`ok` false) an error.
    pub(crate) fn outcome(sweep: &Sweep, case: usize, ok: bool) -> CaseOutcome {
        let result = if ok {
            Ok(sweep
                .models
                .iter()
                .enumerate()
                .map(|(m, &model)| {
                    let x = 1.0 + case as f64 + 0.1 * m as f64;
                    ModelFigures {
                        model,
                        metrics: RunMetrics {
                            model: model.name().to_string(),
                            peak_contact_force_n: 1.0e5 * x + 1.0 / 3.0,
                            min_contact_force_n: 0.0,
                            contact_loss_duration_s: 1.0e-4 * x,
                            peak_rail_acceleration_m_s2: 3.0e3 * x,
                            mean_force_before_impact_n: 1.0e5,
                            peak_force_position_m: 0.01,
                        },
                        overall_force_db: 150.0 + x,
                        overall_acceleration_db: 130.0 + x,
                        track_lwa_db: Some(100.0 + x),
                        sel_db: (model == ContactModel::Hertz).then_some(80.0 + x),
                        lafmax_db: Some(85.0 + x),
                        baseline_sel_db: None,
                        baseline_lafmax_db: Some(75.0),
                    }
                })
                .collect())
        } else {
            Err(CaseError::Write {
                path: PathBuf::from("o/cases/case-000000"),
                message: "disk full".into(),
            })
        };
        CaseOutcome {
            index: case,
            result,
            wall_s: 0.5 + case as f64,
        }
    }

    /// Write into `dir` the manifest of `sweep`'s shard `shard` and the records of `cases`
    /// (successful but for those in `failed`); returns the manifest.
    pub(crate) fn write_dir(
        dir: &Path,
        sweep: &Sweep,
        shard: Option<Shard>,
        cases: &[usize],
        failed: &[usize],
    ) -> Manifest {
        let manifest = Manifest::new(sweep, shard);
        manifest.write(dir).unwrap();
        for &c in cases {
            let o = outcome(sweep, c, !failed.contains(&c));
            Record::of(sweep, &manifest.fingerprint, &o)
                .write(dir)
                .unwrap();
        }
        manifest
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{outcome, speed_sweep, write_dir};
    use super::*;

    #[test]
    fn record_rows_hold_the_figures_in_round_trip_text_under_the_header() {
        let sweep = speed_sweep(&[10.0, 20.0]);
        let head = header(&["vehicle.speed_m_s".to_string()]);
        let col = |name: &str| head.iter().position(|h| h == name).unwrap();
        let o = outcome(&sweep, 1, true);
        let r = Record::of(&sweep, "fp", &o);
        assert!(r.is_ok());
        assert_eq!(r.rows.len(), 2, "one row per model");
        let figures = o.result.as_ref().unwrap();
        for (row, f) in r.rows.iter().zip(figures) {
            assert_eq!(row.len(), head.len());
            assert_eq!(row[col("case")], "1");
            assert_eq!(row[col("vehicle.speed_m_s")], "20");
            assert_eq!(row[col("model")], f.model.name());
            // Shortest round-trip text: parsing gives the same f64 bit for bit.
            let peak: f64 = row[col("peak_contact_force_n")].parse().unwrap();
            assert_eq!(peak.to_bits(), f.metrics.peak_contact_force_n.to_bits());
            assert_eq!(row[col("baseline_sel_db")], "", "None is an empty cell");
            assert_eq!(row[col("status")], STATUS_OK);
        }
        let e = Record::of(&sweep, "fp", &outcome(&sweep, 0, false));
        assert!(!e.is_ok());
        assert_eq!(e.rows.len(), 2);
        for row in &e.rows {
            assert!(FIGURE_COLUMNS.iter().all(|c| row[col(c)].is_empty()));
            assert_eq!(row[col("status")], STATUS_ERROR);
            assert_eq!(row[col("message")], e.message);
            assert!(e.message.contains("disk full"), "{}", e.message);
        }
        assert_eq!(e.checksum, e.checksum_of());
    }

    #[test]
    fn an_edited_record_is_refused_naming_its_file_and_case() {
        let sweep = speed_sweep(&[10.0, 20.0, 30.0]);
        let dir = tempfile::tempdir().unwrap();
        let m = write_dir(dir.path(), &sweep, None, &[0, 1, 2], &[]);
        let records = read_records(dir.path(), &m.fingerprint).unwrap();
        assert_eq!(records.keys().copied().collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!(shard_records(dir.path(), &m).unwrap(), records);
        // One digit of one figure changed by hand: the JSON stays valid.
        let path = record_path(dir.path(), 1);
        let text = std::fs::read_to_string(&path).unwrap();
        let peak = &records[&1].rows[0][3];
        let edited = peak.replacen('2', "9", 1);
        assert_ne!(&edited, peak);
        std::fs::write(&path, text.replacen(peak.as_str(), &edited, 1)).unwrap();
        let e = read_records(dir.path(), &m.fingerprint).unwrap_err();
        match &e {
            SweepDirError::EditedRecord { path: p, case } => {
                assert_eq!((p, *case), (&path, 1));
            }
            other => panic!("expected EditedRecord, got {other}"),
        }
        let msg = e.to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        assert!(msg.contains("delete the file to run case 1 again"), "{msg}");
        // A record of another sweep is refused naming both fingerprints.
        std::fs::write(&path, text).unwrap();
        let e = read_records(dir.path(), "another").unwrap_err();
        assert!(matches!(e, SweepDirError::ForeignRecord { .. }), "{e}");
        assert!(e.to_string().contains("expected another"), "{e}");
    }

    #[test]
    fn a_shard_without_all_its_records_is_refused_naming_the_first_missing_case() {
        let sweep = speed_sweep(&[10.0, 20.0, 30.0, 40.0, 50.0]);
        let dir = tempfile::tempdir().unwrap();
        let shard = crate::sweep::Shard { index: 1, count: 2 };
        // Case 0 belongs to another shard: ignored; case 3 of this shard is missing.
        let m = write_dir(dir.path(), &sweep, Some(shard), &[0, 1], &[]);
        let e = shard_records(dir.path(), &m).unwrap_err();
        assert!(
            matches!(e, SweepDirError::MissingRecord { case: 3, .. }),
            "{e}"
        );
        Record::of(&sweep, &m.fingerprint, &outcome(&sweep, 3, false))
            .write(dir.path())
            .unwrap();
        let records = shard_records(dir.path(), &m).unwrap();
        assert_eq!(records.keys().copied().collect::<Vec<_>>(), [1, 3]);
    }
}
