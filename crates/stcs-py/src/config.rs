//! `stcs.Config`: a validated [`stcs_cli::config::Config`], and overrides
//! given as Python values.
//!
//! A preset or file is loaded by [`stcs_cli::config::load`]; overrides are
//! then applied to its resolved TOML tree, key by dotted key, and the tree
//! goes back through [`stcs_cli::config::from_table`]: the same checks and
//! the same one-line errors as `--set` (`key `engine.population`: ...`).

use crate::to_py_err;
use anyhow::{Context, Result};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use stcs_cli::config::{self, Config, Overrides, Source};

/// A validated experiment config (what `stcs show-config` prints).
///
/// Made by `stcs.config(...)`; immutable: `with_overrides` returns a new one.
#[pyclass(name = "Config", module = "stcs", frozen)]
#[derive(Clone, Debug)]
pub struct PyConfig {
    /// The config.
    pub config: Config,
    /// Short name for run directories (the preset name or file stem).
    pub name: String,
}

impl PyConfig {
    /// The config with `items` (dotted key, TOML value) applied.
    pub fn apply(&self, items: &[(String, toml::Value)]) -> Result<Self> {
        if items.is_empty() {
            return Ok(self.clone());
        }
        let mut tree: toml::Table = toml::from_str(&self.config.to_toml()?)
            .context("cannot re-read the resolved config")?;
        for (key, value) in items {
            config::set_key(&mut tree, key, value.clone())
                .with_context(|| format!("override `{key}`"))?;
        }
        Ok(Self {
            config: config::from_table(tree)?,
            name: self.name.clone(),
        })
    }
}

#[pymethods]
impl PyConfig {
    /// The full resolved config as TOML text (as written to a run
    /// directory's `config.toml`).
    fn to_toml(&self) -> PyResult<String> {
        self.config.to_toml().map_err(to_py_err)
    }

    /// The config as JSON text (`stcs.Config.to_dict` parses it).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.config).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The name used for default run directories.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// A new config with `overrides` applied: a list of `(dotted_key,
    /// value)` pairs (`stcs.Config.set` builds it from a dict / kwargs).
    fn with_overrides(&self, overrides: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<PyConfig> {
        let items = convert(&overrides)?;
        self.apply(&items).map_err(to_py_err)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, PyConfig>>()
            .is_ok_and(|o| o.config == self.config)
    }

    fn __repr__(&self) -> String {
        format!(
            "stcs.Config(name={:?}, representation={:?}, environment={:?}, trials={}, repeats={}, seed={})",
            self.name,
            format!("{:?}", self.config.representation).to_lowercase(),
            self.config.environment.kind(),
            self.config.trials,
            self.config.repeats,
            self.config.seed
        )
    }
}

/// Load a preset (by name) or a TOML file and apply `overrides`.
#[pyfunction]
pub fn load_config(spec: &str, overrides: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<PyConfig> {
    let items = convert(&overrides)?;
    let source = Source::resolve(spec).map_err(to_py_err)?;
    let base = config::load(&source, &Overrides::default()).map_err(to_py_err)?;
    PyConfig {
        config: base,
        name: source.name,
    }
    .apply(&items)
    .map_err(to_py_err)
}

/// The built-in presets: `(name, description)` pairs.
#[pyfunction]
pub fn presets() -> Vec<(&'static str, &'static str)> {
    config::PRESETS.iter().map(|(n, d, _)| (*n, *d)).collect()
}

/// Convert `(key, Python value)` pairs to TOML values.
pub fn convert(overrides: &[(String, Bound<'_, PyAny>)]) -> PyResult<Vec<(String, toml::Value)>> {
    overrides
        .iter()
        .map(|(k, v)| Ok((k.clone(), to_toml(k, v)?)))
        .collect()
}

/// A Python value as a TOML value: bool, int, float, str, list / tuple,
/// dict; numpy scalars through `__index__` / `__float__`.
fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyValueError::new_err(format!(
                "key `{key}`: {v} is out of range: allowed integers from -2^63 to 2^63 - 1"
            ))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            out.push(to_toml(&format!("{key}[{i}]"), &item?)?);
        }
        return Ok(toml::Value::Array(out));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("key `{key}`: table keys must be strings"))
            })?;
            let value = to_toml(&format!("{key}.{k}"), &item)?;
            t.insert(k, value);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.hasattr("__index__")? {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    if v.hasattr("__float__")? {
        if let Ok(f) = v.extract::<f64>() {
            return Ok(toml::Value::Float(f));
        }
    }
    let ty = v.get_type().name()?;
    Err(PyTypeError::new_err(format!(
        "key `{key}`: a {ty} is not a config value (use bool, int, float, str, list or dict)"
    )))
}
