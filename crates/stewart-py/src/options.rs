//! `stewart.RunOptions`: the core's [`RunOptions`] as one Python class, read from keyword
//! arguments, dicts and TOML through its serde form, so that the binding lists no option.
//!
//! Every option is a field of the core's serde type; its name, its default and its check are
//! there (`defaults.rs`, [`RunOptions::validate`]). A Python value becomes the field's serde
//! value (numbers, strings, lists, dicts; a `Disturbance` or `Sensors` its serde form; NumPy
//! arrays and scalars their Python values), all of them are deserialized at once (an error
//! names the option through its serde path), and the result is validated once. The only
//! field this module names is `model`, whose `Platform` is taken as it is (its serde form is
//! the parameter file, which a run need not write and read back), and the three whose
//! attribute is a stewart object (`model`, `disturbance`, `sensors`).

use std::sync::OnceLock;

use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use stewart_core::RunOptions;
use toml::{Table, Value};

use crate::classes::{PyDisturbance, PyPlatform, PyRunOptions, PySensors};
use crate::convert::input_error;
use crate::errors::IntoPy;

/// The option names, in serde's (alphabetical) order: the keys of the defaults' JSON form,
/// which (unlike TOML's) keeps a `None` as a key.
pub fn fields() -> &'static [String] {
    static FIELDS: OnceLock<Vec<String>> = OnceLock::new();
    FIELDS.get_or_init(|| match serde_json::to_value(RunOptions::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    })
}

fn serde_table(o: &RunOptions) -> PyResult<Table> {
    match Value::try_from(o) {
        Ok(Value::Table(t)) => Ok(t),
        Ok(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(
            "RunOptions did not serialise to a table",
        )),
        Err(e) => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "RunOptions could not be written: {e}"
        ))),
    }
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A Python value as the serde value of option `name` (`None` inside a list is refused).
fn serde_value(py: Python<'_>, name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    let bad = |why: String| input_error(py, name, why);
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Boolean(b.is_true()));
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Ok(Value::Float(f.value()));
    }
    if let Ok(i) = v.cast::<PyInt>() {
        return i
            .extract::<i64>()
            .map(Value::Integer)
            .map_err(|_| bad(format!("{i} is out of range")));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = v.cast::<PyDisturbance>() {
        return Value::try_from(&d.get().inner).map_err(|e| bad(e.to_string()));
    }
    if let Ok(s) = v.cast::<PySensors>() {
        return Value::try_from(&s.get().inner).map_err(|e| bad(e.to_string()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = Table::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| bad("a table's keys must be strings".into()))?;
            if !x.is_none() {
                let key = format!("{name}.{k}");
                t.insert(k, serde_value(py, &key, &x)?);
            }
        }
        return Ok(Value::Table(t));
    }
    if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() {
        let mut a = Vec::new();
        for x in v.try_iter()? {
            let x = x?;
            if x.is_none() {
                return Err(bad("None in a list".into()));
            }
            a.push(serde_value(py, name, &x)?);
        }
        return Ok(Value::Array(a));
    }
    // NumPy arrays and scalars: their Python values.
    if v.hasattr("dtype")? {
        if let Ok(x) = v.call_method0("tolist") {
            if !x.is(v) {
                return serde_value(py, name, &x);
            }
        }
    }
    Err(bad(format!(
        "expected a number, a string, a list or a table, got {} {:.60}",
        type_name(v),
        v.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

/// Options from their serde values; an error names `{prefix}{option}` by its serde path.
fn deserialize(py: Python<'_>, t: Table, prefix: &str) -> PyResult<RunOptions> {
    serde_path_to_error::deserialize(Value::Table(t)).map_err(|e| {
        let path = e.path().to_string();
        let mut msg = e.into_inner().message().to_string();
        if let Some(names) = names_of(&path).filter(|_| !msg.contains("unknown variant")) {
            msg = format!("{msg}; expected {names}");
        }
        input_error(py, &format!("{prefix}{path}"), msg)
    })
}

/// The names an option that is one of a few names (an enum, whose default is a string)
/// takes, as serde lists them (`` `rk4` or `rk3` ``); None for other options.
fn names_of(option: &str) -> Option<String> {
    let defaults = serde_table(&RunOptions::default()).ok()?;
    if !matches!(defaults.get(option), Some(Value::String(_))) {
        return None;
    }
    let mut probe = Table::new();
    probe.insert(option.to_string(), Value::String("\u{1}".into()));
    let e = Value::Table(probe).try_into::<RunOptions>().err()?;
    let msg = e.message().to_string();
    msg.split_once("expected ")
        .map(|(_, names)| names.to_string())
}

/// `base` with `changes` (name, value) applied and checked once: an unknown name, a value of
/// the wrong kind or out of its range raises `InputError` naming `{prefix}{option}`. `None`
/// is the option's default.
pub fn run_options<'py>(
    py: Python<'py>,
    base: Option<&PyRunOptions>,
    changes: impl IntoIterator<Item = (String, Bound<'py, PyAny>)>,
    prefix: &str,
) -> PyResult<PyRunOptions> {
    let (mut given, mut model) = match base {
        Some(b) => (b.given.clone(), b.inner.model.clone()),
        None => (Table::new(), None),
    };
    for (key, value) in changes {
        let name = format!("{prefix}{key}");
        if !fields().contains(&key) {
            return Err(input_error(
                py,
                &name,
                format!(
                    "no such run option; expected one of {}",
                    fields().join(", ")
                ),
            ));
        }
        given.remove(&key);
        if key == "model" {
            model = match value.cast::<PyPlatform>() {
                Ok(p) => Some(p.get().inner.clone()),
                Err(_) if value.is_none() => None,
                // Its parameter file (a dict, as `Platform.to_dict` gives it).
                Err(_) => {
                    let mut t = Table::new();
                    t.insert(key, serde_value(py, &name, &value)?);
                    deserialize(py, t, prefix)?.model
                }
            };
        } else if !value.is_none() {
            given.insert(key, serde_value(py, &name, &value)?);
        }
    }
    let mut inner = deserialize(py, given.clone(), prefix)?;
    let canonical = serde_table(&inner)?;
    inner.model = model;
    inner.validate().map_err(|e| {
        let err = crate::errors::to_pyerr(py, &e);
        if prefix.is_empty() {
            err
        } else {
            crate::errors::prefixed_pyerr(py, prefix.trim_end_matches('.'), err)
        }
    })?;
    Ok(PyRunOptions {
        inner,
        given,
        canonical,
    })
}

/// `options` (default: the defaults) with `changes` on top: `options` as it is when there
/// are no changes (it was checked when made), else [`run_options`].
pub fn resolve<'py>(
    py: Python<'py>,
    options: Option<&PyRunOptions>,
    changes: Vec<(String, Bound<'py, PyAny>)>,
    prefix: &str,
) -> PyResult<PyRunOptions> {
    match options {
        Some(o) if changes.is_empty() => Ok(o.clone()),
        _ => run_options(py, options, changes, prefix),
    }
}

/// The (name, value) pairs of a keyword dict.
pub fn pairs<'py>(
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let mut out = Vec::new();
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            out.push((k.extract::<String>()?, v));
        }
    }
    Ok(out)
}

fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyTuple::new(py, items)?.into_any()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
    })
}

#[pymethods]
impl PyRunOptions {
    #[new]
    #[pyo3(signature = (**options))]
    fn new(py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        run_options(py, None, pairs(options)?, "")
    }

    /// A copy with some options changed (`None`: back to the default), checked once.
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        run_options(py, Some(self), pairs(changes)?, "")
    }

    /// The option names (alphabetical).
    #[staticmethod]
    fn fields() -> Vec<String> {
        fields().to_vec()
    }

    /// The options as plain data (numbers, strings, tuples, dicts; `None` for an unset one):
    /// their serde form, which `RunOptions.from_dict` reads back; `model` is its parameter
    /// file as `Platform.to_dict` gives it.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let all = serde_table(&self.inner)?;
        let d = PyDict::new(py);
        for name in fields() {
            match all.get(name) {
                Some(v) => d.set_item(name, to_py(py, v)?)?,
                None => d.set_item(name, py.None())?,
            }
        }
        Ok(d)
    }

    /// Options from a dict of option names (as `to_dict` writes, or any subset).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Self> {
        run_options(py, None, pairs(Some(d))?, "")
    }

    /// The options as a TOML document (`inf` included; an unset option is left out).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// Options from a TOML document of option names (what `to_toml` writes).
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        let table: Table = text
            .parse()
            .map_err(|e: toml::de::Error| input_error(py, "run options", e.message()))?;
        let d = PyDict::new(py);
        for (k, v) in &table {
            d.set_item(k, to_py(py, v)?)?;
        }
        run_options(py, None, pairs(Some(&d))?, "")
    }

    /// RK4 (drive) substeps per control period these options give on `platform`'s
    /// actuators (the actuator's own when `substeps` is None), without building a plant.
    fn resolved_substeps(&self, py: Python<'_>, platform: &PyPlatform) -> PyResult<usize> {
        Ok(self.inner.substeps(&platform.inner).py_err(py)?.per_period)
    }

    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match name {
            "model" => match &self.inner.model {
                Some(m) => Ok(Bound::new(py, PyPlatform { inner: m.clone() })?.into_any()),
                None => Ok(py.None().into_bound(py)),
            },
            "disturbance" => Ok(Bound::new(
                py,
                PyDisturbance {
                    inner: self.inner.disturbance.clone(),
                },
            )?
            .into_any()),
            "sensors" => Ok(Bound::new(
                py,
                PySensors {
                    inner: self.inner.sensors.clone(),
                },
            )?
            .into_any()),
            _ if fields().iter().any(|f| f == name) => match self.canonical.get(name) {
                Some(v) => to_py(py, v),
                None => Ok(py.None().into_bound(py)),
            },
            _ => Err(PyAttributeError::new_err(format!(
                "RunOptions has no option {name:?}"
            ))),
        }
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyRunOptions>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        let d = RunOptions::default();
        let defaults = serde_table(&d).unwrap_or_default();
        let mut parts: Vec<String> = fields()
            .iter()
            .filter(|f| self.canonical.get(*f) != defaults.get(*f))
            .filter_map(|f| self.canonical.get(f).map(|v| format!("{f}={v}")))
            .collect();
        if self.inner.model.is_some() {
            parts.push("model=Platform(...)".into());
        }
        format!("RunOptions({})", parts.join(", "))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let d = PyDict::new(py);
        for (k, v) in &self.given {
            d.set_item(k, to_py(py, v)?)?;
        }
        if let Some(m) = &self.inner.model {
            d.set_item("model", Bound::new(py, PyPlatform { inner: m.clone() })?)?;
        }
        let from_dict = py.get_type::<PyRunOptions>().getattr("from_dict")?;
        PyTuple::new(
            py,
            [from_dict.into_any(), PyTuple::new(py, [d])?.into_any()],
        )
    }
}
