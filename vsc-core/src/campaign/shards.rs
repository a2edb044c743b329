//! Shards that can be checked and joined: a [`Manifest`] for each shard's
//! table (what campaign it is part of, which shard, its columns, rows and
//! SHA-256), and [`merge`], which verifies a set of shards and joins them
//! into the whole campaign's table, byte for byte the table one unsharded
//! call writes.
//!
//! ```
//! use vsc_core::campaign::{merge, Manifest, Plan, Shard};
//!
//! // Two shards of a 4-run campaign, as `CsvSink` writes them.
//! let whole = Plan { runs: 4, seed: 7, ..Plan::default() };
//! let parts = [
//!     ("run,lost_at,x\n0,,1.0\n1,,2.0\n", Shard::new(1, 2).unwrap()),
//!     ("run,lost_at,x\n2,,3.0\n3,,4.0\n", Shard::new(2, 2).unwrap()),
//! ];
//! let shards: Vec<(Manifest, Vec<u8>)> = parts
//!     .iter()
//!     .map(|(csv, shard)| {
//!         let plan = Plan { shard: *shard, ..whole };
//!         let m = Manifest::of(&plan, "lag k~U[1,2]", csv.as_bytes()).unwrap();
//!         // Written next to the table, read back as text:
//!         (Manifest::parse(&m.to_text()).unwrap(), csv.as_bytes().to_vec())
//!     })
//!     .collect();
//! let joined = merge(&shards).unwrap();
//! assert_eq!(joined, b"run,lost_at,x\n0,,1.0\n1,,2.0\n2,,3.0\n3,,4.0\n");
//! ```

use sha2::{Digest, Sha256};

use super::{Plan, Shard};

/// The first line of a manifest's text, and its format's version.
pub const MANIFEST_FORMAT: &str = "vsc-campaign-shard 1";

/// What a shard's table is: its campaign (runs, seed and a fingerprint of
/// everything else the caller's runs depend on: the loop, the dispersion,
/// the span, the measures), its shard, its header, its rows and the
/// SHA-256 of its bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Manifest {
    /// Runs of the whole campaign.
    pub runs: usize,
    /// The campaign's seed.
    pub seed: u64,
    /// This table's shard.
    pub shard: Shard,
    /// The caller's fingerprint of what else the runs depend on (one line;
    /// shards of different fingerprints are never joined).
    pub fingerprint: String,
    /// The table's header line (without its newline).
    pub header: String,
    /// The table's rows after the header: one a run of the shard.
    pub rows: usize,
    /// The SHA-256 of the table's bytes, in lower-case hex.
    pub sha256: String,
}

/// Why shards cannot be described or joined.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MergeError {
    /// A manifest's text is not one (the line and what was wrong).
    #[error("manifest line {line}: {why}")]
    Manifest {
        /// The line, from 1.
        line: usize,
        /// What was wrong with it.
        why: String,
    },
    /// A table is not what its manifest says (its shard and why).
    #[error("shard {shard}: {why}")]
    Table {
        /// The shard.
        shard: Shard,
        /// What differs.
        why: String,
    },
    /// Two shards belong to different campaigns.
    #[error("shard {shard} is of another campaign: its {field} is {got}, shard {first}'s {expected}")]
    Mismatch {
        /// The shard that differs.
        shard: Shard,
        /// The first shard.
        first: Shard,
        /// What differs (`runs`, `seed`, `shards`, `fingerprint`, `header`).
        field: &'static str,
        /// Its value.
        got: String,
        /// The first shard's.
        expected: String,
    },
    /// The shards do not cover the campaign once each.
    #[error("{0}")]
    Cover(String),
}

/// `bytes` in lower-case hexadecimal (a digest as manifests write it).
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of `bytes`, in lower-case hexadecimal.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

impl Manifest {
    /// The manifest of `table` (a header line, then one row a run of
    /// `plan`'s shard, each ending in a newline), shard of `plan`'s
    /// campaign, with the caller's `fingerprint`.
    ///
    /// # Errors
    /// [`MergeError::Table`] for a table without a header, whose rows are
    /// not one a run of the shard, or a fingerprint of more than one line.
    pub fn of(plan: &Plan, fingerprint: &str, table: &[u8]) -> Result<Self, MergeError> {
        let bad = |why: String| MergeError::Table {
            shard: plan.shard,
            why,
        };
        if fingerprint.contains('\n') {
            return Err(bad("the fingerprint must be one line".into()));
        }
        let (header, rows) = split(table).map_err(bad)?;
        let want = plan.range().len();
        if rows != want {
            return Err(bad(format!("{rows} rows for its {want} runs")));
        }
        Ok(Manifest {
            runs: plan.runs,
            seed: plan.seed,
            shard: plan.shard,
            fingerprint: fingerprint.to_owned(),
            header,
            rows,
            sha256: sha256_hex(table),
        })
    }

    /// The manifest as text: [`MANIFEST_FORMAT`], then `key = value` lines.
    pub fn to_text(&self) -> String {
        format!(
            "{MANIFEST_FORMAT}\nruns = {}\nseed = {}\nshard = {}\nfingerprint = {}\nheader = {}\nrows = {}\nsha256 = {}\n",
            self.runs, self.seed, self.shard, self.fingerprint, self.header, self.rows, self.sha256
        )
    }

    /// Reads [`Manifest::to_text`]'s text back, strictly: every key once,
    /// in order, nothing else.
    ///
    /// # Errors
    /// [`MergeError::Manifest`] naming the line.
    pub fn parse(text: &str) -> Result<Self, MergeError> {
        let err = |line: usize, why: &str| MergeError::Manifest {
            line,
            why: why.to_owned(),
        };
        let mut lines = text.lines();
        if lines.next() != Some(MANIFEST_FORMAT) {
            return Err(err(
                1,
                "not a shard manifest (the first line must be \"vsc-campaign-shard 1\")",
            ));
        }
        const KEYS: [&str; 7] = ["runs", "seed", "shard", "fingerprint", "header", "rows", "sha256"];
        let mut v = Vec::with_capacity(KEYS.len());
        for (k, key) in KEYS.iter().enumerate() {
            let line = k + 2;
            let l = lines
                .next()
                .ok_or_else(|| err(line, &format!("missing (expected \"{key} = ...\")")))?;
            let value = l
                .strip_prefix(key)
                .and_then(|r| r.strip_prefix(" = "))
                .ok_or_else(|| err(line, &format!("expected \"{key} = ...\", found {l:?}")))?;
            v.push(value);
        }
        if let Some(l) = lines.next() {
            return Err(err(KEYS.len() + 2, &format!("unexpected line {l:?}")));
        }
        let number = |k: usize| {
            v[k].parse::<u64>()
                .map_err(|_| err(k + 2, &format!("{} = {:?}: a whole number", KEYS[k], v[k])))
        };
        let shard = v[2].parse::<Shard>().map_err(|e| err(4, &e.to_string()))?;
        if v[6].len() != 64
            || !v[6]
                .bytes()
                .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
        {
            return Err(err(8, "sha256: 64 lower-case hex digits"));
        }
        Ok(Manifest {
            runs: number(0)? as usize,
            seed: number(1)?,
            shard,
            fingerprint: v[3].to_owned(),
            header: v[4].to_owned(),
            rows: number(5)? as usize,
            sha256: v[6].to_owned(),
        })
    }
}

/// The header (without its newline) and the number of rows of a table.
fn split(table: &[u8]) -> Result<(String, usize), String> {
    let text = core::str::from_utf8(table).map_err(|_| "not UTF-8 text".to_owned())?;
    if !text.ends_with('\n') {
        return Err("its last line does not end in a newline (cut short?)".into());
    }
    let mut lines = text.lines();
    let header = lines.next().filter(|h| !h.is_empty()).ok_or("no header line")?;
    Ok((header.to_owned(), lines.count()))
}

/// Verifies `shards` (each a manifest and its table's bytes, in any
/// order) and joins their tables in shard order: the header once, then
/// every shard's rows, the bytes of the whole campaign's table. Checked:
/// every table's SHA-256, header and rows against its manifest; one
/// campaign (runs, seed, shard count, fingerprint, header); every shard
/// `1/N .. N/N` exactly once.
///
/// # Errors
/// [`MergeError`] naming the shard and what differs, or the shards
/// missing or given twice.
pub fn merge(shards: &[(Manifest, Vec<u8>)]) -> Result<Vec<u8>, MergeError> {
    let Some((first, _)) = shards.first() else {
        return Err(MergeError::Cover("no shards to merge".into()));
    };
    for (m, table) in shards {
        let bad = |why: String| MergeError::Table { shard: m.shard, why };
        let sha = sha256_hex(table);
        if sha != m.sha256 {
            return Err(bad(format!(
                "its table's SHA-256 is {sha}, its manifest says {} (changed or cut short)",
                m.sha256
            )));
        }
        let (header, rows) = split(table).map_err(bad)?;
        if header != m.header || rows != m.rows {
            return Err(bad("its table's header or row count is not its manifest's".into()));
        }
        let want = m.shard.range(m.runs).len();
        if rows != want {
            return Err(bad(format!("{rows} rows for its {want} runs")));
        }
        let differs = |field: &'static str, got: String, expected: String| {
            (got != expected).then_some(MergeError::Mismatch {
                shard: m.shard,
                first: first.shard,
                field,
                got,
                expected,
            })
        };
        let mismatch = differs("runs", m.runs.to_string(), first.runs.to_string())
            .or_else(|| differs("seed", m.seed.to_string(), first.seed.to_string()))
            .or_else(|| differs("shards", m.shard.n().to_string(), first.shard.n().to_string()))
            .or_else(|| differs("fingerprint", m.fingerprint.clone(), first.fingerprint.clone()))
            .or_else(|| differs("header", m.header.clone(), first.header.clone()));
        if let Some(e) = mismatch {
            return Err(e);
        }
    }
    let n = first.shard.n();
    let mut order: Vec<Option<usize>> = vec![None; n];
    for (i, (m, _)) in shards.iter().enumerate() {
        let slot = &mut order[m.shard.k() - 1];
        if slot.is_some() {
            return Err(MergeError::Cover(format!("shard {} is given twice", m.shard)));
        }
        *slot = Some(i);
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| order[k - 1].is_none())
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Cover(format!(
            "missing shard(s) {}",
            missing.join(", ")
        )));
    }
    let mut out = Vec::new();
    for (j, i) in order.into_iter().flatten().enumerate() {
        let table = &shards[i].1;
        let body = if j == 0 {
            &table[..]
        } else {
            let nl = table
                .iter()
                .position(|&b| b == b'\n')
                .map_or(table.len(), |p| p + 1);
            &table[nl..]
        };
        out.extend_from_slice(body);
    }
    Ok(out)
}
