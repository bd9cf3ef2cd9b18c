//! The batch journal: an append-only file with one record per finished run, so that a
//! batch killed at any moment (`kill -9`, a power cut) continues where it stopped.
//!
//! Each record is one line, `CCCCCCCC JSON\n`, where `CCCCCCCC` is the CRC-32 (IEEE
//! 802.3, as zlib and PNG compute it) of the JSON text in hex. Reading stops at the first
//! line that is incomplete (no newline), fails its check or does not parse; the file is
//! cut back to the end of the last good record, so a torn last write is dropped and the
//! run it held is simply run again. The first record identifies the batch (its
//! fingerprint and parameter paths); a journal of another batch is never resumed.
//!
//! Every record is written with one `write` call as soon as its run finishes, so a killed
//! process loses no finished run; `fsync` runs at most once a second (and at the end), so
//! a power cut loses at most the last second's runs, which are then run again.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{Read as _, Seek as _, SeekFrom, Write as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The journal format's name and version, in its first record.
pub const FORMAT: &str = "ridelab batch journal 1";

/// One finished run as the journal holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub run: u64,
    /// Parameter values, in the order of the header's `parameters`.
    pub params: Vec<f64>,
    /// Kept metric values in the order of the columns record (`null` where a run lacks
    /// one); absent for a failed run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Vec<Option<f64>>>,
    #[serde(default)]
    pub steps: u64,
    #[serde(default)]
    pub rejected_steps: u64,
    /// Why the run failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Simulated and wall time of the run (for the real-time factor; not in the tables).
    #[serde(default)]
    pub simulated_s: f64,
    #[serde(default)]
    pub wall_s: f64,
}

/// The kinds of record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Record {
    Header {
        format: String,
        fingerprint: String,
        parameters: Vec<String>,
    },
    /// The kept metrics (name, unit), fixed by the first successful run.
    Columns {
        metrics: Vec<(String, String)>,
    },
    Run(RunRecord),
}

/// What an existing journal held.
#[derive(Debug, Clone, Default)]
pub struct Contents {
    pub columns: Option<Vec<(String, String)>>,
    pub runs: Vec<RunRecord>,
    /// Bytes dropped from the end (a torn or damaged tail).
    pub dropped_bytes: u64,
}

/// An open journal, appended to by one writer at a time.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
    last_sync: Instant,
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// One record as a line.
fn line(record: &Record) -> Result<Vec<u8>> {
    let json = serde_json::to_string(record)
        .map_err(|e| Error::invalid("journal", format!("cannot encode a record: {e}")))?;
    let mut out = format!("{:08x} ", crc32fast::hash(json.as_bytes())).into_bytes();
    out.extend_from_slice(json.as_bytes());
    out.push(b'\n');
    Ok(out)
}

/// The record of one complete line (without its newline), if it passes its check.
fn parse_line(bytes: &[u8]) -> Option<Record> {
    if bytes.len() < 10 || bytes[8] != b' ' {
        return None;
    }
    let crc = u32::from_str_radix(std::str::from_utf8(&bytes[..8]).ok()?, 16).ok()?;
    let json = &bytes[9..];
    if crc32fast::hash(json) != crc {
        return None;
    }
    serde_json::from_slice(json).ok()
}

impl Journal {
    /// Opens the journal at `path` for the batch `fingerprint` with `parameters`, creating
    /// it if missing. An existing journal is read back (its good records returned, a bad
    /// tail cut off); one of another batch is refused with a message naming the file.
    pub fn open(path: &Path, fingerprint: &str, parameters: &[String]) -> Result<(Self, Contents)> {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| io(path, e))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(|e| io(path, e))?;
        let mut contents = Contents::default();
        let mut good = 0usize;
        let mut header_seen = false;
        let mut seen = std::collections::BTreeSet::new();
        while let Some(n) = bytes[good..].iter().position(|&b| b == b'\n') {
            let Some(record) = parse_line(&bytes[good..good + n]) else {
                break;
            };
            match record {
                Record::Header {
                    format,
                    fingerprint: f,
                    parameters: p,
                } => {
                    if header_seen {
                        break;
                    }
                    if format != FORMAT || f != fingerprint || p != parameters {
                        return Err(Error::invalid(
                            "",
                            format!(
                                "{}: this journal belongs to another batch (the batch file, its scenario or the ridelab version changed since it was written); remove it to start again, or restore the batch as it was to continue",
                                path.display()
                            ),
                        ));
                    }
                    header_seen = true;
                }
                _ if !header_seen => break,
                Record::Columns { metrics } => {
                    if contents.columns.is_some() {
                        break;
                    }
                    contents.columns = Some(metrics);
                }
                Record::Run(r) => {
                    let width = contents.columns.as_ref().map_or(0, Vec::len);
                    let fits = r.params.len() == parameters.len()
                        && r.metrics.as_ref().is_none_or(|m| m.len() == width)
                        && (r.metrics.is_some() != r.error.is_some());
                    if !fits {
                        break;
                    }
                    if seen.insert(r.run) {
                        contents.runs.push(r);
                    }
                }
            }
            good += n + 1;
        }
        contents.dropped_bytes = (bytes.len() - good) as u64;
        let mut journal = Self {
            path: path.to_path_buf(),
            file,
            last_sync: Instant::now(),
        };
        if contents.dropped_bytes > 0 {
            journal.file.set_len(good as u64).map_err(|e| io(path, e))?;
        }
        journal
            .file
            .seek(SeekFrom::Start(good as u64))
            .map_err(|e| io(path, e))?;
        if !header_seen {
            journal.append(&Record::Header {
                format: FORMAT.into(),
                fingerprint: fingerprint.into(),
                parameters: parameters.to_vec(),
            })?;
        }
        Ok((journal, contents))
    }

    /// Appends a record in one write; syncs to disk if the last sync is a second old.
    pub fn append(&mut self, record: &Record) -> Result<()> {
        let bytes = line(record)?;
        self.file.write_all(&bytes).map_err(|e| io(&self.path, e))?;
        if self.last_sync.elapsed() >= Duration::from_secs(1) {
            self.sync()?;
        }
        Ok(())
    }

    /// Forces the records to disk.
    pub fn sync(&mut self) -> Result<()> {
        self.last_sync = Instant::now();
        self.file.sync_data().map_err(|e| io(&self.path, e))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn run(i: u64) -> Record {
        Record::Run(RunRecord {
            run: i,
            params: vec![0.1 * i as f64],
            metrics: Some(vec![Some(1.0 / 3.0), None]),
            steps: 10,
            rejected_steps: 1,
            error: None,
            simulated_s: 5.0,
            wall_s: 0.01,
        })
    }

    #[test]
    fn torn_tail_is_dropped_and_other_batches_refused() {
        let dir = std::env::temp_dir().join(format!("ridelab-journal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("j");
        let params = vec!["a.b".to_string()];
        {
            let (mut j, c) = Journal::open(&p, "f1", &params).unwrap();
            assert!(c.runs.is_empty());
            j.append(&Record::Columns {
                metrics: vec![("m".into(), "1".into()), ("n".into(), "m".into())],
            })
            .unwrap();
            for i in 0..3 {
                j.append(&run(i)).unwrap();
            }
        }
        // A torn last record: half a line.
        let full = std::fs::read(&p).unwrap();
        let mut torn = full.clone();
        torn.extend_from_slice(&line(&run(3)).unwrap()[..20]);
        std::fs::write(&p, &torn).unwrap();
        let (_, c) = Journal::open(&p, "f1", &params).unwrap();
        assert_eq!(c.runs.len(), 3);
        assert_eq!(c.dropped_bytes, 20);
        assert_eq!(std::fs::read(&p).unwrap(), full);
        assert_eq!(
            c.runs[0],
            match run(0) {
                Record::Run(r) => r,
                _ => unreachable!(),
            }
        );
        // A flipped byte inside a record: that record and everything after it go.
        let mut bad = full.clone();
        let at = full.len() - 5;
        bad[at] ^= 1;
        std::fs::write(&p, &bad).unwrap();
        let (_, c) = Journal::open(&p, "f1", &params).unwrap();
        assert_eq!(c.runs.len(), 2);
        // Another fingerprint: refused, file untouched.
        let before = std::fs::read(&p).unwrap();
        let e = Journal::open(&p, "f2", &params).unwrap_err().to_string();
        assert!(e.contains("belongs to another batch"), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), before);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
