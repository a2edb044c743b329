//! The tables of `vsc.alv.monte_carlo` and `vsc.alv.merge`: each table
//! ([`table`], a `vsc.alv.Table`) carries its campaign (laws, runs, seed,
//! shard, the scenario's fingerprint) and a SHA-256 of that and its
//! columns; [`merge`] checks a set of shards as the command line's `merge`
//! checks shard directories (one definition,
//! [`alv_pitch::campaign::order_shards`]), verifies every table against its
//! SHA-256, and joins them into the table one unsharded call returns,
//! bit for bit.

use alv_pitch::campaign::{self, Campaign, ShardPart};
use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use sha2::{Digest, Sha256};

use crate::errors;

/// The keys of a table's `campaign`, in order.
const KEYS: [&str; 6] = ["laws", "runs", "seed", "shard", "scenario", "sha256"];

/// What `allowed` says of a shard that is not a table of the campaign.
const A_TABLE: &str = "a table that vsc.alv.monte_carlo returned (a vsc.alv.Table), as it returned it";

/// The SHA-256 of a table: its campaign's identity (`c`, the scenario's
/// fingerprint `scenario`), then each column's name and values (a float64
/// or bool array's bytes, a list of str's texts). `None` for a column of
/// another kind.
fn digest(c: &Campaign, scenario: &str, columns: &Bound<'_, PyDict>) -> PyResult<Option<String>> {
    let mut h = Sha256::new();
    let laws: Vec<&str> = c.laws.iter().map(|l| l.name()).collect();
    h.update(format!(
        "{} {} {} {} {}\n",
        laws.join(","),
        c.runs,
        c.seed,
        c.shard,
        scenario
    ));
    for (name, v) in columns.iter() {
        let Ok(name) = name.cast::<PyString>() else {
            return Ok(None);
        };
        let name = name.to_cow()?;
        h.update((name.len() as u64).to_le_bytes());
        h.update(name.as_bytes());
        if let Ok(a) = v.extract::<PyReadonlyArray1<'_, f64>>() {
            h.update(b"f");
            h.update((a.len() as u64).to_le_bytes());
            for x in a.as_array().iter() {
                h.update(x.to_bits().to_le_bytes());
            }
        } else if let Ok(a) = v.extract::<PyReadonlyArray1<'_, bool>>() {
            h.update(b"b");
            h.update((a.len() as u64).to_le_bytes());
            for &x in a.as_array().iter() {
                h.update([u8::from(x)]);
            }
        } else if let Ok(l) = v.cast::<PyList>() {
            h.update(b"s");
            h.update((l.len() as u64).to_le_bytes());
            for x in l.iter() {
                let Ok(x) = x.cast::<PyString>() else {
                    return Ok(None);
                };
                let x = x.to_cow()?;
                h.update((x.len() as u64).to_le_bytes());
                h.update(x.as_bytes());
            }
        } else {
            return Ok(None);
        }
    }
    Ok(Some(vsc_core::campaign::hex(&h.finalize())))
}

/// The table of `columns` (a campaign's `runs.csv` by column) of the
/// campaign `c` flown with the scenario of fingerprint `scenario`: a
/// `vsc.alv.Table` whose `campaign` says so.
pub fn table<'py>(
    py: Python<'py>,
    columns: Bound<'py, PyDict>,
    c: &Campaign,
    scenario: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let sha = digest(c, scenario, &columns)?.expect("the engine's columns are arrays and lists of str");
    let laws: Vec<&str> = c.laws.iter().map(|l| l.name()).collect();
    let id = PyDict::new(py);
    id.set_item(KEYS[0], laws)?;
    id.set_item(KEYS[1], c.runs)?;
    id.set_item(KEYS[2], c.seed)?;
    id.set_item(KEYS[3], (c.shard.k(), c.shard.n()))?;
    id.set_item(KEYS[4], scenario)?;
    id.set_item(KEYS[5], sha)?;
    py.import("vsc.alv")?.getattr("Table")?.call1((columns, id))
}

/// The campaign, scenario fingerprint and columns of `shards[i]`, when it
/// is a table of `monte_carlo` whose SHA-256 is of them.
fn part<'py>(i: usize, v: &Bound<'py, PyAny>) -> PyResult<(ShardPart, Bound<'py, PyDict>)> {
    let label = format!("shards[{i}]");
    let not_table = || errors::text_field(&label, &crate::framework::shown(v), A_TABLE);
    let columns = v.cast::<PyDict>().map_err(|_| not_table())?;
    let id = v.getattr("campaign").map_err(|_| not_table())?;
    let id = id.cast::<PyDict>().map_err(|_| not_table())?;
    let get = |k: &str| id.get_item(k).ok().flatten().ok_or_else(not_table);
    let laws = get(KEYS[0])?
        .extract::<Vec<String>>()
        .map_err(|_| not_table())?
        .iter()
        .map(|l| super::law(l).map_err(|_| not_table()))
        .collect::<PyResult<Vec<_>>>()?;
    let runs = get(KEYS[1])?.extract::<usize>().map_err(|_| not_table())?;
    let seed = get(KEYS[2])?.extract::<u64>().map_err(|_| not_table())?;
    let (k, n) = get(KEYS[3])?
        .extract::<(usize, usize)>()
        .map_err(|_| not_table())?;
    let shard = campaign::Shard::new(k, n).map_err(|_| not_table())?;
    let scenario = get(KEYS[4])?.extract::<String>().map_err(|_| not_table())?;
    let sha = get(KEYS[5])?.extract::<String>().map_err(|_| not_table())?;
    let c = Campaign {
        laws,
        runs,
        seed,
        shard,
    };
    if digest(&c, &scenario, columns)?.as_deref() != Some(sha.as_str()) {
        return Err(errors::text_field(
            &label,
            &format!("a table of shard {shard} whose columns or campaign are not those of its sha256 (changed since monte_carlo returned it)"),
            A_TABLE,
        ));
    }
    let p = ShardPart {
        source: label.into(),
        campaign: c,
        scenario,
    };
    Ok((p, columns.clone()))
}

/// The pieces of one column joined in order. A column is typed in each
/// table by its own fields (as pandas' `read_csv` types a file): the reason
/// a run was lost is text in a shard with a lost run and all-empty (a NaN
/// array) in one without. Joined, it is text, as in the unsharded table,
/// the empty fields `""` again (no text column of the campaign holds a
/// number).
fn join<'py>(
    py: Python<'py>,
    numpy: &Bound<'py, PyModule>,
    pieces: &[Bound<'py, PyAny>],
) -> PyResult<Bound<'py, PyAny>> {
    if !pieces.iter().any(|p| p.is_instance_of::<PyList>()) {
        return numpy.call_method1("concatenate", (PyTuple::new(py, pieces)?,));
    }
    let all = PyList::empty(py);
    let empty = PyString::new(py, "");
    for p in pieces {
        if p.is_instance_of::<PyList>() {
            for x in p.try_iter()? {
                all.append(x?)?;
            }
        } else {
            let nan = p
                .extract::<PyReadonlyArray1<'_, f64>>()
                .ok()
                .filter(|a| a.as_array().iter().all(|x| x.is_nan()));
            let Some(nan) = nan else {
                return Err(errors::text_field(
                    "shards",
                    "a column that is text in one shard and holds values of another kind in another",
                    A_TABLE,
                ));
            };
            for _ in 0..nan.len() {
                all.append(&empty)?;
            }
        }
    }
    Ok(all.into_any())
}

/// Joins the shards of a campaign, as ``alv-pitch merge`` joins shard
/// directories: the same checks (one campaign: the laws, runs, seed,
/// shard count and scenario; every shard once) with the same messages, and
/// each table verified against its ``campaign["sha256"]``.
///
/// Parameters
/// ----------
/// shards : sequence of Table
///     The tables :func:`monte_carlo` returned with ``shard=(k, n)``, for
///     every ``k`` of one ``n``, in any order (as a Dask ``gather`` gives
///     them, say).
///
/// Returns
/// -------
/// Table
///     The whole campaign's table: bit for bit (columns and ``campaign``)
///     what one unsharded :func:`monte_carlo` call returns.
///
/// Raises
/// ------
/// FieldError
///     A shard that is not a table of :func:`monte_carlo`, or whose columns
///     or campaign changed since (``field`` is ``shards[i]``).
/// OptionError
///     No shards, a shard given twice or shards missing (``option`` is
///     ``shards``).
/// InputError
///     A shard of another campaign or scenario than the first.
#[pyfunction]
pub fn merge<'py>(py: Python<'py>, shards: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let items: Vec<Bound<'py, PyAny>> =
        if shards.is_instance_of::<PyDict>() || shards.is_instance_of::<PyString>() {
            return Err(errors::text_field(
                "shards",
                &crate::framework::shown(shards),
                "a sequence of tables of vsc.alv.monte_carlo",
            ));
        } else {
            shards
                .try_iter()
                .map_err(|_| {
                    errors::text_field(
                        "shards",
                        &crate::framework::shown(shards),
                        "a sequence of tables of vsc.alv.monte_carlo",
                    )
                })?
                .collect::<PyResult<_>>()?
        };
    let parts = items
        .iter()
        .enumerate()
        .map(|(i, v)| part(i, v))
        .collect::<PyResult<Vec<_>>>()?;
    let ids: Vec<ShardPart> = parts.iter().map(|(p, _)| p.clone()).collect();
    let order = campaign::order_shards(&ids, "").map_err(errors::input)?;
    let first = &parts[order[0]];
    let names: Vec<Bound<'py, PyAny>> = first.1.keys().iter().collect();
    for &i in &order {
        let keys: Vec<Bound<'py, PyAny>> = parts[i].1.keys().iter().collect();
        let same = keys.len() == names.len()
            && keys
                .iter()
                .zip(&names)
                .try_fold(true, |ok, (a, b)| a.eq(b).map(|e| ok && e))?;
        if !same {
            return Err(errors::text_field(
                format!("shards[{i}]"),
                "a table of other columns than the first shard's",
                A_TABLE,
            ));
        }
    }
    let numpy = py.import("numpy")?;
    let joined = PyDict::new(py);
    for name in names {
        let pieces: Vec<Bound<'py, PyAny>> = order
            .iter()
            .map(|&i| parts[i].1.as_any().get_item(&name))
            .collect::<PyResult<_>>()?;
        joined.set_item(&name, join(py, &numpy, &pieces)?)?;
    }
    let whole = Campaign {
        shard: campaign::Shard::WHOLE,
        ..first.0.campaign.clone()
    };
    table(py, joined, &whole, &first.0.scenario)
}
