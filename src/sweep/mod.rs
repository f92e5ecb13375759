//! Parameter studies: a sweep file expanded into validated cases.
//!
//! A sweep names a base scenario, the contact models and one or more *axes*, each a dotted
//! scenario key with its values ([`mod@file`]). The axes combine as a Cartesian product (`grid`,
//! the last axis varying fastest) or element-wise (`zip`). Each case's scenario is the base
//! scenario as a TOML value with the axis keys set (`wheel_surface.flats.0.length_m` indexes
//! the array `flats`; an inline-table value sets the keys it names), deserialised and
//! validated by the scenario's own rules, so a sweep refuses exactly what a scenario file
//! would, naming the axis and the case. All cases are built before any runs.
//!
//! One unit-friendly alias: `vehicle.speed_km_h` sets `vehicle.speed_m_s` to the value / 3.6.
//!
//! The [`Sweep::fingerprint`] (SHA-256 of the models and every case's complete scenario)
//! identifies a sweep across processes: resumed runs and merged shards must carry the same one.
//! This module only reads files; running the cases is [`run`]. A sweep's output directory
//! (manifest, case records, sweep.csv) is [`manifest`] and [`records`]; continuing one is
//! [`resume`], combining shards [`merge`].

pub mod file;
pub mod manifest;
pub mod merge;
pub mod records;
pub mod resume;
pub mod run;

pub use file::{
    AxisSpec, ContactName, DEFAULT_MAX_CASES, RangeSpec, Spacing, SweepFile, SweepMode,
};
pub use manifest::{Manifest, Shard, SweepDirError};
pub use merge::{Merged, merge_shards};
pub use records::Record;
pub use resume::{ResumePlan, plan_resume};

use crate::Scenario;
use crate::error::InvalidValue;
use crate::scenario::ScenarioError;
use crate::simulation::ContactModel;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Why a sweep file cannot be used. Every message names the file, and the axis and case
/// where one is at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The sweep file could not be read.
    #[error("cannot read sweep file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The TOML did not parse or has unknown keys.
    #[error("sweep file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (key and line).
        message: String,
    },
    /// The base scenario is unusable.
    #[error("sweep file {path}: base scenario")]
    Base {
        /// The sweep file.
        path: PathBuf,
        /// The cause.
        source: ScenarioError,
    },
    /// Something is wrong with the sweep as a whole (no axis, zip lengths, no model).
    #[error("sweep file {path}: {message}")]
    Invalid {
        /// The sweep file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// One axis is wrong in itself (empty, bad range, key that does not exist).
    #[error("sweep file {path}: axis {axis} (`{key}`): {message}")]
    Axis {
        /// The sweep file.
        path: PathBuf,
        /// 1-based axis number, in file order.
        axis: usize,
        /// Its key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// One case's scenario is refused.
    #[error("sweep file {path}: {culprit}case {case} ({label}): {message}")]
    Case {
        /// The sweep file.
        path: PathBuf,
        /// "axis N (`key`), " when one axis is at fault, else empty.
        culprit: String,
        /// Case index (0-based, as in sweep.csv).
        case: usize,
        /// The case's axis values, `key = value, ...`.
        label: String,
        /// The scenario's error.
        message: String,
    },
}

/// One axis: the key as written in the sweep file and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted key as written (the column name in sweep.csv).
    pub key: String,
    /// Its values, in order.
    pub values: Vec<toml::Value>,
}

/// One case: its index, the value of every axis and the complete, validated scenario.
#[derive(Debug, Clone)]
pub struct Case {
    /// Index in the sweep (row order of sweep.csv).
    pub index: usize,
    /// One value per axis.
    pub values: Vec<toml::Value>,
    /// The scenario with the axis values applied.
    pub scenario: Scenario,
}

/// A sweep with all its cases built and validated.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// Models run for every case, in file order.
    pub models: Vec<ContactModel>,
    /// Grid or zip.
    pub mode: SweepMode,
    /// The axes, in file order.
    pub axes: Vec<Axis>,
    /// Every case, by index.
    pub cases: Vec<Case>,
}

/// Keys accepted in place of a scenario key: (alias, scenario key, factor to SI).
const ALIASES: &[(&str, &str, f64)] = &[("vehicle.speed_km_h", "vehicle.speed_m_s", 1.0 / 3.6)];

/// Text of an axis value as it appears in sweep.csv and messages: numbers in Rust's shortest
/// round-trip form, strings bare, tables and arrays as inline TOML.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format!("{x}"),
        toml::Value::Integer(i) => format!("{i}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::String(s) => s.clone(),
        toml::Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, v)| format!("{k} = {}", inline(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        toml::Value::Array(a) => {
            format!("[{}]", a.iter().map(inline).collect::<Vec<_>>().join(", "))
        }
        other => other.to_string(),
    }
}

/// A value as it would be written inside an inline table (strings quoted).
fn inline(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => toml::Value::String(s.clone()).to_string(),
        other => value_text(other),
    }
}

/// `k1 = v1, k2 = v2` for a case.
fn case_label(axes: &[Axis], values: &[toml::Value]) -> String {
    axes.iter()
        .zip(values)
        .map(|(a, v)| format!("{} = {}", a.key, value_text(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Set `value` at the dotted `key` of `root` (see the module doc); `Err` says why the key
/// does not exist or the value does not fit.
fn set_key(root: &mut toml::Value, key: &str, value: &toml::Value) -> Result<(), String> {
    let mut node = root;
    let mut path = String::new();
    for seg in key.split('.') {
        let here = if path.is_empty() {
            "the scenario".to_string()
        } else {
            format!("`{path}`")
        };
        node = match node {
            toml::Value::Table(t) => {
                let keys = t.keys().cloned().collect::<Vec<_>>().join(", ");
                t.get_mut(seg)
                    .ok_or_else(|| format!("{here} has no key `{seg}` (its keys: {keys})"))?
            }
            toml::Value::Array(a) => {
                let n = a.len();
                let i: usize = seg.parse().map_err(|_| {
                    format!("{here} is an array: expected an element index, found `{seg}`")
                })?;
                a.get_mut(i).ok_or_else(|| {
                    format!(
                        "{here} has {n} element(s) in the base scenario, so index {i} does not \
                         exist (give the element in the base scenario)"
                    )
                })?
            }
            _ => {
                return Err(format!(
                    "{here} is a value, not a section: `{seg}` cannot follow"
                ));
            }
        };
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(seg);
    }
    assign(node, value, key)
}

/// Replace `slot` by `value`: a float slot takes integers, an integer slot takes integral
/// floats, a table slot takes the keys of an inline table one by one.
fn assign(slot: &mut toml::Value, value: &toml::Value, key: &str) -> Result<(), String> {
    match (&mut *slot, value) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => *slot = toml::Value::Float(*i as f64),
        (toml::Value::Integer(_), toml::Value::Float(x)) => {
            if x.fract() == 0.0 && x.abs() < 9.0e15 {
                *slot = toml::Value::Integer(*x as i64);
            } else {
                return Err(format!("`{key}` is an integer, {x} is not"));
            }
        }
        (toml::Value::Table(t), toml::Value::Table(new)) => {
            for (k, v) in new {
                let sub = t
                    .get_mut(k)
                    .ok_or_else(|| format!("`{key}` has no key `{k}`"))?;
                assign(sub, v, &format!("{key}.{k}"))?;
            }
        }
        _ => *slot = value.clone(),
    }
    Ok(())
}

/// The scenario key (and the value to store) for an axis key and value, through [`ALIASES`].
/// The scenario key an axis key sets (an alias's target, else the key itself).
fn canonical_key(key: &str) -> &str {
    ALIASES
        .iter()
        .find(|(alias, _, _)| *alias == key)
        .map_or(key, |(_, target, _)| target)
}

/// The message for a sweep (or axis) of `count` `what`s above `max_cases`.
fn too_many(count: usize, what: &str, max_cases: usize) -> String {
    let count = if count == usize::MAX {
        "more than 2^64".to_string()
    } else {
        count.to_string()
    };
    format!(
        "{count} {what}, more than max_cases = {max_cases}: set a larger `max_cases` at the top \
         of the sweep file, or split the study into several sweeps"
    )
}

fn resolve_alias(key: &str, value: &toml::Value) -> Result<(String, toml::Value), String> {
    match ALIASES.iter().find(|(alias, _, _)| *alias == key) {
        None => Ok((key.to_string(), value.clone())),
        Some((alias, target, factor)) => {
            let x = match value {
                toml::Value::Float(x) => *x,
                toml::Value::Integer(i) => *i as f64,
                other => return Err(format!("`{alias}` takes numbers, not `{other}`")),
            };
            Ok((target.to_string(), toml::Value::Float(x * factor)))
        }
    }
}

/// The scenario key named by a validation error, in dotted form (`flats[0]` -> `flats.0`).
fn error_key(e: &ScenarioError) -> Option<String> {
    match e {
        ScenarioError::Invalid(InvalidValue { what: key, .. }) => {
            Some(key.replace('[', ".").replace(']', ""))
        }
        _ => None,
    }
}

impl Sweep {
    /// Read, expand and validate a sweep file (and its base scenario).
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Expand and validate sweep text; `path` names it and anchors the base scenario's path.
    /// The steps: the base scenario (`base_scenario`), the models (`models_of`), each
    /// axis checked against the base (`axis_of`), the case count (`check_grid_size`),
    /// then every case's scenario built and validated.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, SweepError> {
        let file: SweepFile = toml::from_str(text).map_err(|e| SweepError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| SweepError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let base = base_scenario(&file, path)?;
        let models = models_of(&file).map_err(invalid)?;
        if file.axis.is_empty() {
            return Err(invalid(
                "no [[axis]]: expected at least one axis (key + values or range)".into(),
            ));
        }
        let base_value = toml::Value::try_from(&base).map_err(|e| {
            invalid(format!(
                "the base scenario cannot be represented as TOML: {e}"
            ))
        })?;
        let mut axes = Vec::new();
        for (i, spec) in file.axis.iter().enumerate() {
            let axis = axis_of(spec, &axes, &base_value, file.max_cases).map_err(|message| {
                SweepError::Axis {
                    path: path.to_path_buf(),
                    axis: i + 1,
                    key: spec.key.clone(),
                    message,
                }
            })?;
            axes.push(axis);
        }
        check_grid_size(&axes, file.mode, file.max_cases).map_err(invalid)?;
        let combos = combinations(&axes, file.mode).map_err(invalid)?;
        let mut cases = Vec::with_capacity(combos.len());
        for (index, values) in combos.into_iter().enumerate() {
            let scenario = case_scenario(&base, &base_value, &axes, &values).map_err(
                |(culprit, message)| SweepError::Case {
                    path: path.to_path_buf(),
                    culprit: culprit
                        .map(|a| format!("axis {} (`{}`), ", a + 1, axes[a].key))
                        .unwrap_or_default(),
                    case: index,
                    label: case_label(&axes, &values),
                    message,
                },
            )?;
            cases.push(Case {
                index,
                values,
                scenario,
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            models,
            mode: file.mode,
            axes,
            cases,
        })
    }

    /// `key = value, ...` of a case.
    pub fn label(&self, case: &Case) -> String {
        case_label(&self.axes, &case.values)
    }

    /// Hex SHA-256 identifying this sweep: the models, the axis keys and, for every case, its
    /// axis values and complete scenario TOML (so a changed base scenario changes it too).
    pub fn fingerprint(&self) -> String {
        let mut h = Sha256::new();
        h.update(b"railimpact-sweep-v1\n");
        for m in &self.models {
            h.update(m.name().as_bytes());
            h.update(b"\n");
        }
        for a in &self.axes {
            h.update(a.key.as_bytes());
            h.update(b"\n");
        }
        for c in &self.cases {
            h.update(format!("case {}: {}\n", c.index, self.label(c)).as_bytes());
            h.update(c.scenario.to_toml_string().as_bytes());
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// The sweep's base scenario: the file `scenario` names (relative to the sweep file's
/// directory), or the built-in default.
fn base_scenario(file: &SweepFile, path: &Path) -> Result<Scenario, SweepError> {
    let Some(p) = &file.scenario else {
        return Ok(Scenario::default());
    };
    let p = Path::new(p);
    let resolved = match path.parent() {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p.to_path_buf(),
    };
    Scenario::load(&resolved).map_err(|source| SweepError::Base {
        path: path.to_path_buf(),
        source,
    })
}

/// The contact models of `contact` in file order (both, Hertz first, when it is absent);
/// `Err` when one is named twice or the list is empty.
fn models_of(file: &SweepFile) -> Result<Vec<ContactModel>, String> {
    let mut models = Vec::new();
    for c in file
        .contact
        .clone()
        .unwrap_or(vec![ContactName::Hertz, ContactName::Nonhertz])
    {
        let m = match c {
            ContactName::Hertz => ContactModel::Hertz,
            ContactName::Nonhertz => ContactModel::NonHertz,
        };
        if models.contains(&m) {
            return Err(format!("contact names `{}` twice", m.name()));
        }
        models.push(m);
    }
    if models.is_empty() {
        return Err("contact = []: expected at least one of \"hertz\", \"nonhertz\"".into());
    }
    Ok(models)
}

/// One axis from its spec: refused when an earlier axis sets the same scenario key (aliases
/// resolved), when it has more than `max_cases` values (counted before any is built), both
/// or neither of `values` and `range`, a bad range or no value, or when its key does not
/// exist in the base scenario (`base_value`, probed with the first value).
fn axis_of(
    spec: &AxisSpec,
    earlier: &[Axis],
    base_value: &toml::Value,
    max_cases: usize,
) -> Result<Axis, String> {
    if let Some(a) = earlier
        .iter()
        .find(|a| canonical_key(&a.key) == canonical_key(&spec.key))
    {
        return Err(if a.key == spec.key {
            "the same key is already an earlier axis".into()
        } else {
            format!(
                "`{}` and the earlier axis `{}` set the same scenario key `{}`: one axis per key",
                spec.key,
                a.key,
                canonical_key(&spec.key)
            )
        });
    }
    // The count is known before any value is built: a huge range or list is refused with its
    // size, not by a failed allocation or hours of expansion.
    let count = match (&spec.values, &spec.range) {
        (Some(v), None) => v.len(),
        (None, Some(r)) => r.count,
        _ => 0,
    };
    if count > max_cases {
        return Err(too_many(count, "values", max_cases));
    }
    let values = match (&spec.values, &spec.range) {
        (Some(v), None) => v.clone(),
        (None, Some(r)) => r.values()?.into_iter().map(toml::Value::Float).collect(),
        (Some(_), Some(_)) => return Err("give either `values` or `range`, not both".into()),
        (None, None) => {
            return Err(
                "no values: expected `values = [...]` or `range = { start, stop, count }`".into(),
            );
        }
    };
    if values.is_empty() {
        return Err("values = []: an axis needs at least one value".into());
    }
    // The key must exist in the scenario, whatever the value.
    let mut probe = base_value.clone();
    let (k, v) = resolve_alias(&spec.key, &values[0])?;
    set_key(&mut probe, &k, &v)?;
    Ok(Axis {
        key: spec.key.clone(),
        values,
    })
}

/// A grid's case count (the product of the axes' lengths, overflow included) is at most
/// `max_cases`; a zip's is its axes' common length, checked by [`combinations`].
fn check_grid_size(axes: &[Axis], mode: SweepMode, max_cases: usize) -> Result<(), String> {
    if mode != SweepMode::Grid {
        return Ok(());
    }
    let total = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()));
    match total {
        Some(n) if n <= max_cases => Ok(()),
        Some(n) => Err(too_many(n, "cases", max_cases)),
        None => Err(too_many(usize::MAX, "cases", max_cases)),
    }
}

/// `scenario` with the dotted `key` set to `value` as one sweep axis sets it (the alias
/// `vehicle.speed_km_h`, array indices, an integer for a float key, an inline table for the
/// keys it names), deserialised and validated by the scenario's own rules. `Err` names the key
/// and why it or the value is refused.
pub fn with_key(scenario: &Scenario, key: &str, value: &toml::Value) -> Result<Scenario, String> {
    let base_value = toml::Value::try_from(scenario)
        .map_err(|e| format!("the scenario cannot be represented as TOML: {e}"))?;
    let axes = [Axis {
        key: key.to_string(),
        values: vec![value.clone()],
    }];
    case_scenario(scenario, &base_value, &axes, std::slice::from_ref(value))
        .map_err(|(_, message)| format!("`{key}` = {}: {message}", value_text(value)))
}

/// The axis values of every case, in case order.
fn combinations(axes: &[Axis], mode: SweepMode) -> Result<Vec<Vec<toml::Value>>, String> {
    match mode {
        SweepMode::Zip => {
            let n = axes[0].values.len();
            if let Some(a) = axes.iter().find(|a| a.values.len() != n) {
                let lengths = axes
                    .iter()
                    .map(|a| format!("`{}` has {}", a.key, a.values.len()))
                    .collect::<Vec<_>>()
                    .join(", ");
                return Err(format!(
                    "mode = \"zip\" needs axes of equal length, but `{}` differs ({lengths})",
                    a.key
                ));
            }
            Ok((0..n)
                .map(|i| axes.iter().map(|a| a.values[i].clone()).collect())
                .collect())
        }
        SweepMode::Grid => {
            let total: usize = axes.iter().map(|a| a.values.len()).product();
            Ok((0..total)
                .map(|mut i| {
                    let mut v = vec![toml::Value::Boolean(false); axes.len()];
                    for (slot, a) in v.iter_mut().zip(axes).rev() {
                        *slot = a.values[i % a.values.len()].clone();
                        i /= a.values.len();
                    }
                    v
                })
                .collect())
        }
    }
}

/// The validated scenario of one case; on error, the axis at fault (when one is) and why.
fn case_scenario(
    base: &Scenario,
    base_value: &toml::Value,
    axes: &[Axis],
    values: &[toml::Value],
) -> Result<Scenario, (Option<usize>, String)> {
    let mut doc = base_value.clone();
    let mut targets = Vec::with_capacity(axes.len());
    for (i, (a, v)) in axes.iter().zip(values).enumerate() {
        let (k, v) = resolve_alias(&a.key, v).map_err(|m| (Some(i), m))?;
        set_key(&mut doc, &k, &v).map_err(|m| (Some(i), m))?;
        targets.push(k);
    }
    let mut scenario: Scenario = doc.try_into().map_err(|e: toml::de::Error| {
        // A type mismatch: the message names the field's dotted path.
        let msg = e.to_string().trim().replace('\n', " ");
        let dotted = msg.replace('[', ".").replace(']', "");
        let culprit = targets
            .iter()
            .position(|k| dotted.contains(&format!("`{k}`")));
        (culprit, msg)
    })?;
    scenario.base_dir = base.base_dir.clone();
    scenario.validate().map_err(|e| {
        let culprit = error_key(&e).and_then(|k| {
            targets
                .iter()
                .position(|t| *t == k || k.starts_with(&format!("{t}.")))
        });
        (culprit, e.to_string())
    })?;
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(text: &str) -> Result<Sweep, SweepError> {
        Sweep::from_toml_str(text, Path::new("test-sweep.toml"))
    }

    #[test]
    fn grid_is_the_cartesian_product_last_axis_fastest() {
        let s = sweep(
            r#"
            [[axis]]
            key = "vehicle.speed_m_s"
            values = [5.0, 10.0, 20.0]
            [[axis]]
            key = "vehicle.static_load_n"
            range = { start = 30000, stop = 40000, count = 2 }
            "#,
        )
        .unwrap();
        assert_eq!(s.cases.len(), 6);
        let pairs: Vec<(f64, f64)> = s
            .cases
            .iter()
            .map(|c| {
                (
                    c.scenario.vehicle.speed_m_s,
                    c.scenario.vehicle.static_load_n,
                )
            })
            .collect();
        assert_eq!(
            pairs,
            vec![
                (5.0, 30000.0),
                (5.0, 40000.0),
                (10.0, 30000.0),
                (10.0, 40000.0),
                (20.0, 30000.0),
                (20.0, 40000.0)
            ]
        );
        // Everything else is the base scenario.
        let mut c = s.cases[3].scenario.clone();
        c.vehicle.speed_m_s = Scenario::default().vehicle.speed_m_s;
        c.vehicle.static_load_n = Scenario::default().vehicle.static_load_n;
        assert_eq!(c, Scenario::default());
        assert_eq!(s.models, vec![ContactModel::Hertz, ContactModel::NonHertz]);
    }

    #[test]
    fn zip_pairs_values_and_alias_converts_km_h() {
        let s = sweep(
            r#"
            contact = ["nonhertz"]
            mode = "zip"
            [[axis]]
            key = "vehicle.speed_km_h"
            values = [36, 72]
            [[axis]]
            key = "contact.hertz"
            values = [{ curvature_processing = false }, { mattress_filter = false }]
            "#,
        )
        .unwrap();
        assert_eq!(s.cases.len(), 2);
        // 36 km/h = 10 m/s exactly up to the rounding of 1/3.6.
        assert!((s.cases[0].scenario.vehicle.speed_m_s - 10.0).abs() < 1e-14);
        let h0 = &s.cases[0].scenario.contact.hertz;
        let h1 = &s.cases[1].scenario.contact.hertz;
        assert_eq!(
            value_text(&s.cases[0].values[1]),
            "{ curvature_processing = false }"
        );
        assert!(!h0.curvature_processing && h0.mattress_filter);
        assert!(h1.curvature_processing && !h1.mattress_filter);
        assert_eq!(s.models, vec![ContactModel::NonHertz]);
    }

    #[test]
    fn array_index_sets_a_flat_and_integer_keys_take_integral_floats() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("base.toml"),
            "[wheel_surface]\nmeasured_map = \"\"\n[[wheel_surface.flats]]\nshape = \"fresh\"\nlength_m = 0.05\n",
        )
        .unwrap();
        let text = r#"
            scenario = "base.toml"
            [[axis]]
            key = "wheel_surface.flats.0.length_m"
            range = { start = 0.03, stop = 0.06, count = 4, spacing = "linear" }
            [[axis]]
            key = "mesh.bays"
            values = [60.0]
            "#;
        let s = Sweep::from_toml_str(text, &dir.path().join("s.toml")).unwrap();
        let lengths: Vec<f64> = s
            .cases
            .iter()
            .map(|c| c.scenario.wheel_surface.flats[0].length_m)
            .collect();
        assert_eq!(lengths.len(), 4);
        assert_eq!((lengths[0], lengths[3]), (0.03, 0.06));
        assert_eq!(s.cases[0].scenario.mesh.bays, 60);
        assert_eq!(s.cases[0].scenario.base_dir.as_deref(), Some(dir.path()));
    }

    fn message(text: &str) -> String {
        sweep(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_files_name_the_problem() {
        let m = message("[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [1.0]\nunit = \"m/s\"\n");
        assert!(m.contains("unknown field `unit`"), "{m}");
        let m = message("[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = []\n");
        assert!(
            m.contains("axis 1 (`vehicle.speed_m_s`)") && m.contains("values = []"),
            "{m}"
        );
        let m = message("[[axis]]\nkey = \"vehicle.sped_m_s\"\nvalues = [1.0]\n");
        assert!(m.contains("`vehicle` has no key `sped_m_s`"), "{m}");
        let m = message(
            "mode = \"zip\"\n[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [1.0, 2.0]\n\
             [[axis]]\nkey = \"vehicle.static_load_n\"\nvalues = [1.0]\n",
        );
        assert!(
            m.contains("equal length") && m.contains("`vehicle.static_load_n` has 1"),
            "{m}"
        );
        let m = message(
            "[[axis]]\nkey = \"vehicle.static_load_n\"\nvalues = [30000.0]\n\
             [[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0, -5.0]\n",
        );
        assert!(
            m.contains("axis 2 (`vehicle.speed_m_s`), case 1 (")
                && m.contains("vehicle.speed_m_s = -5")
                && m.contains("expected a finite value > 0"),
            "{m}"
        );
        let m = message("[[axis]]\nkey = \"wheel_surface.flats.0.length_m\"\nvalues = [0.05]\n");
        assert!(m.contains("has 0 element(s)"), "{m}");
        let m = message("[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [\"fast\"]\n");
        assert!(m.contains("axis 1") && m.contains("case 0"), "{m}");
        let m = message("contact = []\n[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [1.0]\n");
        assert!(m.contains("at least one of"), "{m}");
        assert!(message("contact = [\"hertz\"]\n").contains("no [[axis]]"));
    }

    #[test]
    fn huge_sweeps_and_alias_pairs_are_refused_before_expansion() {
        // A range of 1e9 values and a grid of 1e12 cases are refused by their count at once
        // (the old code tried to allocate them).
        let t = std::time::Instant::now();
        let m = message(
            "[[axis]]\nkey = \"vehicle.speed_m_s\"\nrange = { start = 10.0, stop = 20.0, count = 1000000000 }\n",
        );
        assert!(
            m.contains("1000000000 values, more than max_cases = 10000"),
            "{m}"
        );
        let axis = |key: &str| {
            format!(
                "[[axis]]\nkey = \"{key}\"\nrange = {{ start = 1.0, stop = 2.0, count = 10000 }}\n"
            )
        };
        let grid = [
            "vehicle.speed_m_s",
            "vehicle.static_load_n",
            "support.pad_stiffness_n_per_m",
        ]
        .map(axis)
        .concat();
        let m = message(&grid);
        assert!(
            m.contains("1000000000000 cases, more than max_cases = 10000"),
            "{m}"
        );
        assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
        // Raised in the file: accepted.
        let s = sweep("max_cases = 20000\n[[axis]]\nkey = \"vehicle.speed_m_s\"\nrange = { start = 10.0, stop = 20.0, count = 12000 }\n").unwrap();
        assert_eq!(s.cases.len(), 12000);
        // km/h and m/s of the speed are one key: two axes on it are refused.
        let m = message(
            "[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [10.0, 15.0]\n\
             [[axis]]\nkey = \"vehicle.speed_km_h\"\nvalues = [40.0, 60.0]\n",
        );
        assert!(
            m.contains("axis 2 (`vehicle.speed_km_h`)")
                && m.contains("set the same scenario key `vehicle.speed_m_s`"),
            "{m}"
        );
    }

    #[test]
    fn fingerprint_follows_the_cases() {
        let a = sweep("[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [5.0, 10.0]\n").unwrap();
        let b = sweep("[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [5.0, 10.0]\n").unwrap();
        let c = sweep("[[axis]]\nkey = \"vehicle.speed_m_s\"\nvalues = [5.0, 11.0]\n").unwrap();
        assert_eq!(a.fingerprint(), b.fingerprint());
        assert_ne!(a.fingerprint(), c.fingerprint());
    }
}
