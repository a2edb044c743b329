//! The files of a campaign directory: streamed writers with their checksums,
//! the manifest, and [`merge`], which verifies every shard while it streams
//! its rows into the merged files.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use vsc_core::campaign::hex;

use super::{is_campaign_of, metrics_csv_header, summary, Campaign, Manifest, Shard, FORMAT, KIND, MAX_RUNS};
use crate::output::DirectorySet;
use alv_pitch::campaign::{order_shards, ShardPart};
use alv_pitch::error::{clip, CampaignFault, Error, Fault, InputError, Param, Refusal, RowFault, MAX_SHOWN};
use alv_pitch::study::Autopilot;

/// The longest line a shard file may hold (a trace row of the longest
/// horizon is about 5 MB).
const MAX_LINE: usize = 16 << 20;

/// The largest manifest read.
pub(super) const MAX_MANIFEST: u64 = 1 << 20;

/// One data file written as a stream, with its checksum and row count.
struct Stream {
    path: PathBuf,
    out: BufWriter<File>,
    hash: Sha256,
    rows: usize,
}

impl Stream {
    fn create(path: PathBuf, header: &str) -> Result<Self, Error> {
        let f = File::create(&path).map_err(|e| Error::io("write", &path, e))?;
        let mut s = Self {
            path,
            out: BufWriter::with_capacity(1 << 16, f),
            hash: Sha256::new(),
            rows: 0,
        };
        s.write(header)?;
        s.rows = 0;
        Ok(s)
    }

    /// Appends whole lines.
    fn write(&mut self, lines: &str) -> Result<(), Error> {
        self.hash.update(lines.as_bytes());
        self.rows += lines.bytes().filter(|&b| b == b'\n').count();
        self.out
            .write_all(lines.as_bytes())
            .map_err(|e| Error::io("write", &self.path, e))
    }

    /// Flushes to the disk; the file's SHA-256 and data rows.
    fn finish(self) -> Result<(String, usize), Error> {
        let path = self.path;
        let f = self
            .out
            .into_inner()
            .map_err(|e| Error::io("write", &path, e.into_error()))?;
        f.sync_all().map_err(|e| Error::io("write", &path, e))?;
        Ok((hex(&self.hash.finalize()), self.rows))
    }
}

/// The two data files of a campaign directory being written.
pub(super) struct Writers {
    runs: Stream,
    traces: Stream,
}

impl Writers {
    /// Creates `runs.csv` and `traces.csv` in `dir`, with their headers.
    pub(super) fn create(dir: &Path, traces_header: &str) -> Result<Self, Error> {
        Ok(Self {
            runs: Stream::create(dir.join("runs.csv"), &metrics_csv_header())?,
            traces: Stream::create(dir.join("traces.csv"), traces_header)?,
        })
    }

    /// Appends the rows of one run (or of several, in order).
    pub(super) fn push(&mut self, runs: &str, traces: &str) -> Result<(), Error> {
        self.runs.write(runs)?;
        self.traces.write(traces)
    }

    /// Flushes both files and writes the manifest of campaign `c` with
    /// scenario fingerprint `scenario`.
    pub(super) fn finish(self, dir: &Path, c: &Campaign, scenario: &str) -> Result<(), Error> {
        let (runs_sha256, rows) = self.runs.finish()?;
        let (traces_sha256, trace_rows) = self.traces.finish()?;
        if rows != trace_rows || rows != c.range().len() * c.laws.len() {
            return Err(Error::Internal(Fault::Rows {
                runs_rows: rows,
                trace_rows,
                runs: c.range().len(),
                laws: c.laws.len(),
            }));
        }
        let r = c.range();
        let m = Manifest {
            format: FORMAT,
            kind: KIND.into(),
            laws: c.laws.clone(),
            runs: c.runs,
            seed: c.seed,
            shard: c.shard.into(),
            range: [r.start, r.end],
            scenario: scenario.into(),
            rows,
            runs_sha256,
            traces_sha256,
        };
        let j = serde_json::to_string_pretty(&m).map_err(|error| {
            Error::Internal(Fault::Json {
                what: "campaign.json",
                error,
            })
        })?;
        let p = dir.join("campaign.json");
        std::fs::write(&p, format!("{j}\n")).map_err(|e| Error::io("write", p, e))
    }
}

/// Opens file `name` of campaign directory `dir` for reading: bad input if
/// the directory or the file is missing.
pub(super) fn open(dir: &Path, name: &'static str) -> Result<File, Error> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(InputError::campaign(dir, name, CampaignFault::NotADirectory).into()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(InputError::campaign(dir, name, CampaignFault::NoDirectory).into())
        }
        Err(e) => return Err(Error::read("shard directory", dir, e)),
    }
    let p = dir.join(name);
    match std::fs::symlink_metadata(&p) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Error::Input(InputError::campaign(
            dir,
            name,
            CampaignFault::Missing,
        ))),
        _ => crate::output::open_input("shard file", &p),
    }
}

/// The manifest of `dir`, checked for what can be checked alone.
pub(super) fn manifest(dir: &Path) -> Result<Manifest, Error> {
    let bad = |fault: CampaignFault| -> Error { InputError::campaign(dir, "campaign.json", fault).into() };
    let mut text = String::new();
    open(dir, "campaign.json")?
        .take(MAX_MANIFEST)
        .read_to_string(&mut text)
        .map_err(|_| bad(CampaignFault::NotUtf8))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| bad(CampaignFault::NotManifest(e)))?;
    if m.format != FORMAT || m.kind != KIND {
        return Err(bad(CampaignFault::Format {
            format: m.format,
            kind: m.kind,
            reads: FORMAT,
            reads_kind: KIND,
        }));
    }
    let shard = Shard::new(m.shard[0], m.shard[1]).map_err(|_| bad(CampaignFault::Impossible))?;
    if m.runs == 0 || m.runs > MAX_RUNS || shard.n() > m.runs || m.laws.is_empty() {
        return Err(bad(CampaignFault::Impossible));
    }
    // Each law once, in the order the tool flies them: a repeated law would
    // be counted as one by the summary (its rows under the first), and no
    // command of the tool writes such a manifest.
    if !m.laws.windows(2).all(|w| w[0] < w[1]) {
        return Err(bad(CampaignFault::Laws { laws: m.laws.clone() }));
    }
    for (field, v) in [
        ("scenario", &m.scenario),
        ("runs_sha256", &m.runs_sha256),
        ("traces_sha256", &m.traces_sha256),
    ] {
        if v.len() != 64
            || !v
                .bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
        {
            return Err(bad(CampaignFault::NotDigest { field }));
        }
    }
    let range = shard.range(m.runs);
    if m.range != [range.start, range.end] || m.rows != range.len() * m.laws.len() {
        return Err(bad(CampaignFault::Misfit));
    }
    Ok(m)
}

/// A data file read line by line, hashing what it reads.
pub(super) struct Lines {
    dir: PathBuf,
    name: &'static str,
    r: BufReader<File>,
    hash: Sha256,
    buf: String,
}

impl Lines {
    /// Opens file `name` of `dir`.
    pub(super) fn open(dir: &Path, name: &'static str) -> Result<Self, Error> {
        Ok(Self {
            dir: dir.to_path_buf(),
            name,
            r: BufReader::with_capacity(1 << 16, open(dir, name)?),
            hash: Sha256::new(),
            buf: String::new(),
        })
    }

    fn bad(&self, fault: CampaignFault) -> Error {
        InputError::campaign(&self.dir, self.name, fault).into()
    }

    /// The next line without its end, `None` at the end of the file.
    ///
    /// # Errors
    /// Bad input for a line that is not UTF-8, longer than [`MAX_LINE`] or
    /// without its end (a cut file).
    pub(super) fn next_line(&mut self) -> Result<Option<&str>, Error> {
        self.buf.clear();
        let n = (&mut self.r)
            .take(MAX_LINE as u64 + 1)
            .read_line(&mut self.buf)
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::InvalidData {
                    self.bad(CampaignFault::NotUtf8)
                } else {
                    Error::io("read", self.dir.join(self.name), e)
                }
            })?;
        if n == 0 {
            return Ok(None);
        }
        self.hash.update(self.buf.as_bytes());
        if !self.buf.ends_with('\n') {
            return Err(self.bad(if n > MAX_LINE {
                CampaignFault::LongLine { max: MAX_LINE }
            } else {
                CampaignFault::Cut
            }));
        }
        Ok(Some(self.buf.trim_end_matches('\n')))
    }

    /// The SHA-256 of everything read.
    pub(super) fn digest(self) -> String {
        hex(&self.hash.finalize())
    }
}

/// Reads data file `name` of shard `dir`, checks its header, every row
/// (index and law in the order of `range` and `laws`, and `body` on the
/// fields) and its checksum against `sum`, handing each row to `out`.
#[allow(clippy::too_many_arguments)]
fn copy_checked(
    dir: &Path,
    name: &'static str,
    header: &str,
    range: std::ops::Range<usize>,
    laws: &[Autopilot],
    sum: &str,
    body: impl Fn(&[&str]) -> Result<(), RowFault>,
    mut out: impl FnMut(&str) -> Result<(), Error>,
) -> Result<(), Error> {
    let bad = |fault: CampaignFault| -> Error { InputError::campaign(dir, name, fault).into() };
    let mut lines = Lines::open(dir, name)?;
    if lines.next_line()? != Some(header.trim_end_matches('\n')) {
        return Err(bad(CampaignFault::Header));
    }
    let mut expected = range.flat_map(|i| laws.iter().map(move |l| (i, l)));
    let mut n = 0;
    while let Some(line) = lines.next_line()? {
        n += 1;
        let fields: Vec<&str> = line.split(',').collect();
        let Some((i, law)) = expected.next() else {
            return Err(bad(CampaignFault::ExtraRow { row: n }));
        };
        let (idx, l) = (
            fields.first().copied().unwrap_or(""),
            fields.get(1).copied().unwrap_or(""),
        );
        if idx.parse::<usize>().ok() != Some(i) || l != law.name() {
            return Err(bad(CampaignFault::OutOfOrder {
                row: n,
                run: clip(idx, MAX_SHOWN),
                law: clip(l, MAX_SHOWN),
                expected_run: i,
                expected_law: *law,
            }));
        }
        body(&fields).map_err(|fault| {
            bad(CampaignFault::BadRow {
                row: n,
                run: i,
                law: *law,
                fault,
            })
        })?;
        let mut row = String::with_capacity(line.len() + 1);
        row.push_str(line);
        row.push('\n');
        out(&row)?;
    }
    if let Some((i, law)) = expected.next() {
        return Err(bad(CampaignFault::EndsBefore { run: i, law: *law }));
    }
    if lines.digest() != sum {
        return Err(bad(CampaignFault::Checksum));
    }
    Ok(())
}

/// Refuses an `out` that is, holds or lies inside one of `shards`.
///
/// # Errors
/// [`InputError::Option`] naming [`Param::Out`].
pub(super) fn refuse_out_in_shards(shards: &[&Path], out: &Path) -> Result<(), Error> {
    let o = crate::output::absolute(out);
    for s in shards {
        let c = crate::output::absolute(s);
        if c == o || o.starts_with(&c) || c.starts_with(&o) {
            return Err(InputError::option(
                Param::Out,
                Refusal::HoldsShard {
                    out: out.to_path_buf(),
                    shard: s.to_path_buf(),
                },
            )
            .into());
        }
    }
    Ok(())
}

/// Merges shard directories into `out`: checks that their manifests belong to one
/// campaign and cover every shard once, then streams their rows in run order into the
/// merged files while verifying every file (see the module docs of [`super`]), and
/// finalizes, writing `out` as a set. Memory does not grow with the runs.
///
/// # Errors
/// [`Error::Input`] naming the shard and the file when the shards do not fit together or
/// one is corrupt, or when `out` is one of them; `out` keeps its previous contents then.
pub fn merge(shards: &[&Path], out: &Path, force: bool) -> Result<(), Error> {
    if shards.is_empty() {
        return Err(InputError::option(Param::Shards, "needs at least one shard directory").into());
    }
    refuse_out_in_shards(shards, out)?;
    let parts = shards
        .iter()
        .map(|d| manifest(d).map(|m| (d.to_path_buf(), m)))
        .collect::<Result<Vec<_>, Error>>()?;
    let ids: Vec<ShardPart> = parts
        .iter()
        .map(|(dir, m)| ShardPart {
            source: dir.clone(),
            campaign: Campaign {
                laws: m.laws.clone(),
                runs: m.runs,
                seed: m.seed,
                shard: Shard::new(m.shard[0], m.shard[1]).expect("manifest checked the shard"),
            },
            scenario: m.scenario.clone(),
        })
        .collect();
    let parts: Vec<(PathBuf, Manifest)> = order_shards(&ids, "campaign.json")?
        .into_iter()
        .map(|i| parts[i].clone())
        .collect();
    let (first_dir, first) = parts[0].clone();
    let whole = Campaign {
        laws: first.laws.clone(),
        runs: first.runs,
        seed: first.seed,
        shard: Shard::WHOLE,
    };
    // The traces' header of the first shard, which every shard must share.
    let traces_header = {
        let mut lines = Lines::open(&first_dir, "traces.csv")?;
        match lines.next_line()? {
            Some(h) if super::is_traces_header(h) => format!("{h}\n"),
            _ => {
                return Err(
                    InputError::campaign(&first_dir, "traces.csv", CampaignFault::TracesHeader).into(),
                )
            }
        }
    };
    let samples = traces_header.trim_end().split(',').count() - 2;
    let set = DirectorySet::open(out, |d| is_campaign_of(d, &whole, &first.scenario), force)?;
    let written = (|| {
        let mut w = Writers::create(set.path(), &traces_header)?;
        let header = metrics_csv_header();
        let width = header.trim_end().split(',').count();
        for (dir, m) in &parts {
            // Checked by `manifest` to be its shard's runs.
            let range = m.range[0]..m.range[1];
            copy_checked(
                dir,
                "runs.csv",
                &header,
                range.clone(),
                &m.laws,
                &m.runs_sha256,
                |f| {
                    if f.len() == width {
                        Ok(())
                    } else {
                        Err(RowFault::Fields {
                            got: f.len(),
                            expected: width,
                        })
                    }
                },
                |row| w.runs.write(row),
            )?;
            copy_checked(
                dir,
                "traces.csv",
                &traces_header,
                range,
                &m.laws,
                &m.traces_sha256,
                |f| {
                    let values = f.get(2..).unwrap_or(&[]);
                    if values.len() != samples {
                        return Err(RowFault::Samples {
                            got: values.len(),
                            expected: samples,
                        });
                    }
                    // Numbers, then (a lost run) empty fields only.
                    let filled = values.iter().take_while(|v| !v.is_empty()).count();
                    if values[..filled].iter().all(|v| v.parse::<f64>().is_ok())
                        && values[filled..].iter().all(|v| v.is_empty())
                    {
                        Ok(())
                    } else {
                        Err(RowFault::NotANumber)
                    }
                },
                |row| w.traces.write(row),
            )?;
        }
        w.finish(set.path(), &whole, &first.scenario)?;
        summary::finalize(set.path())
    })();
    written.map_err(|e| set.shown(e))?;
    set.commit()
}
