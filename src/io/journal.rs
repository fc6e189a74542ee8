//! A crash-proof append-only journal of framed records (a sweep's
//! `variants.partial`). Each record is one line of frame header and its payload:
//!
//! ```text
//! #frame <payload bytes> <checksum> <meta>\n
//! <payload>
//! ```
//!
//! `<checksum>` is 32 hex digits of SHA-256 over the length, the meta text and the
//! payload, so a record that was cut short (a kill or a full disk in the middle of a
//! write) or whose bytes changed is recognised. Records are appended with one write each;
//! a background thread fsyncs the file [`SYNC_DELAY`] after the first record not yet
//! synced (so within [`SYNC_INTERVAL`] of every record, however long the next batch
//! takes), and [`JournalWriter::sync`] syncs at once, so a power loss costs at most that
//! much work. One fsync covers every record written before it: a fast run syncs about
//! once a second, not once a record.
//!
//! Reading stops at the first record that is not whole. If no whole record follows it,
//! it is a torn tail and the caller drops it ([`Scan::Torn`]); if a whole record does
//! follow, the file was damaged in the middle and is refused ([`Scan::Damaged`]).
//!
//! Hand-written: a few dozen lines; the journal crates in the ecosystem are databases or
//! binary formats, and this one stays readable with `less` (payloads are CSV lines).

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use sha2::{Digest, Sha256};

use crate::error::Error;

/// The longest time between a record's write and its fsync.
pub const SYNC_INTERVAL: Duration = Duration::from_secs(2);
/// How long after the first unsynced record the background fsync starts (half the
/// interval: the fsync itself has the other half).
pub const SYNC_DELAY: Duration = Duration::from_secs(1);
/// Records larger than this are refused on reading (a damaged length field).
pub const MAX_RECORD: u64 = 1 << 30;
const TAG: &str = "#frame ";
/// Frame header lines are short; anything longer is damage.
const MAX_HEADER_LINE: u64 = 4096;

fn checksum(meta: &str, payload: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(b"elevib-frame\n");
    h.update(payload.len().to_string().as_bytes());
    h.update(b" ");
    h.update(meta.as_bytes());
    h.update(b"\n");
    h.update(payload);
    super::hash::hex(&h.finalize()[..16])
}

/// The bytes of one framed record.
pub fn frame(meta: &str, payload: &[u8]) -> Vec<u8> {
    debug_assert!(!meta.contains('\n'));
    let head = format!(
        "{TAG}{} {} {meta}\n",
        payload.len(),
        checksum(meta, payload)
    );
    let mut out = Vec::with_capacity(head.len() + payload.len());
    out.extend_from_slice(head.as_bytes());
    out.extend_from_slice(payload);
    out
}

/// One whole record read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub meta: String,
    pub payload: Vec<u8>,
    /// Byte offset of the record's header line.
    pub offset: u64,
}

/// What reading the next record found.
#[derive(Debug, Clone, PartialEq)]
pub enum Scan {
    Record(Record),
    /// The file ends after the last whole record.
    End,
    /// The bytes from `offset` on are not a whole record and no whole record follows:
    /// a write that was cut short. Drop them with [`truncate`].
    Torn {
        offset: u64,
        why: String,
    },
    /// The record at `offset` is damaged but a whole record follows at `next`.
    Damaged {
        offset: u64,
        next: u64,
        why: String,
    },
}

/// Reads records one at a time (memory: one record).
pub struct JournalReader {
    r: BufReader<File>,
    path: PathBuf,
    offset: u64,
    done: bool,
}

impl JournalReader {
    pub fn open(path: &Path) -> Result<JournalReader, Error> {
        let f =
            File::open(path).map_err(|e| Error::io(format!("opening {}", path.display()), e))?;
        Ok(JournalReader {
            r: BufReader::with_capacity(1 << 16, f),
            path: path.to_path_buf(),
            offset: 0,
            done: false,
        })
    }

    fn io(&self, e: std::io::Error) -> Error {
        Error::io(format!("reading {}", self.path.display()), e)
    }

    /// The next record, the end, or what stops the reading (after which it returns
    /// `End`).
    pub fn next_record(&mut self) -> Result<Scan, Error> {
        if self.done {
            return Ok(Scan::End);
        }
        let at = self.offset;
        match read_frame(&mut self.r).map_err(|e| self.io(e))? {
            Parsed::Whole(rec, len) => {
                self.offset += len;
                Ok(Scan::Record(Record { offset: at, ..rec }))
            }
            Parsed::Eof => {
                self.done = true;
                Ok(Scan::End)
            }
            Parsed::Bad(why) => {
                self.done = true;
                match self.find_whole_after(at).map_err(|e| self.io(e))? {
                    Some(next) => Ok(Scan::Damaged {
                        offset: at,
                        next,
                        why,
                    }),
                    None => Ok(Scan::Torn { offset: at, why }),
                }
            }
        }
    }

    /// The offset of the first whole record that starts on a line after `at`, if any.
    fn find_whole_after(&mut self, at: u64) -> std::io::Result<Option<u64>> {
        // Skip the bad header line itself, then try every line that looks like a header.
        self.r.seek(SeekFrom::Start(at))?;
        let mut pos = at + skip_line(&mut self.r)?;
        loop {
            let mut line = Vec::new();
            let n = self
                .r
                .by_ref()
                .take(TAG.len() as u64)
                .read_until(b'\n', &mut line)?;
            if n == 0 {
                return Ok(None);
            }
            if line == TAG.as_bytes() {
                self.r.seek(SeekFrom::Start(pos))?;
                if let Parsed::Whole(..) = read_frame(&mut self.r)? {
                    return Ok(Some(pos));
                }
                self.r.seek(SeekFrom::Start(pos))?;
            } else if line.last() == Some(&b'\n') {
                pos += n as u64;
                continue;
            } else {
                self.r.seek(SeekFrom::Start(pos))?;
            }
            pos += skip_line(&mut self.r)?;
        }
    }
}

/// Reads up to and including the next newline without storing it; returns its length.
fn skip_line(r: &mut impl BufRead) -> std::io::Result<u64> {
    let mut total = 0u64;
    loop {
        let buf = r.fill_buf()?;
        if buf.is_empty() {
            return Ok(total);
        }
        match buf.iter().position(|&b| b == b'\n') {
            Some(i) => {
                r.consume(i + 1);
                return Ok(total + i as u64 + 1);
            }
            None => {
                let n = buf.len();
                r.consume(n);
                total += n as u64;
            }
        }
    }
}

enum Parsed {
    Whole(Record, u64),
    Eof,
    Bad(String),
}

fn read_frame(r: &mut impl BufRead) -> std::io::Result<Parsed> {
    let mut head = Vec::new();
    let n = r
        .by_ref()
        .take(MAX_HEADER_LINE)
        .read_until(b'\n', &mut head)?;
    if n == 0 {
        return Ok(Parsed::Eof);
    }
    if head.last() != Some(&b'\n') {
        return Ok(Parsed::Bad(if n as u64 >= MAX_HEADER_LINE {
            "an over-long frame header".into()
        } else {
            "a frame header cut short".into()
        }));
    }
    let Ok(text) = std::str::from_utf8(&head[..head.len() - 1]) else {
        return Ok(Parsed::Bad("a frame header that is not text".into()));
    };
    let Some(rest) = text.strip_prefix(TAG) else {
        return Ok(Parsed::Bad("no frame header where one should start".into()));
    };
    let mut parts = rest.splitn(3, ' ');
    let (Some(len), Some(sum), meta) = (parts.next(), parts.next(), parts.next().unwrap_or(""))
    else {
        return Ok(Parsed::Bad("a malformed frame header".into()));
    };
    let Ok(len) = len.parse::<u64>() else {
        return Ok(Parsed::Bad("a malformed frame length".into()));
    };
    if len > MAX_RECORD {
        return Ok(Parsed::Bad(format!("a frame length of {len} bytes")));
    }
    let mut payload = Vec::new();
    let got = r.by_ref().take(len).read_to_end(&mut payload)?;
    if (got as u64) < len {
        return Ok(Parsed::Bad(format!(
            "a record cut short ({got} of {len} bytes)"
        )));
    }
    if checksum(meta, &payload) != sum {
        return Ok(Parsed::Bad("a record whose checksum does not match".into()));
    }
    Ok(Parsed::Whole(
        Record {
            meta: meta.to_string(),
            payload,
            offset: 0,
        },
        n as u64 + len,
    ))
}

/// Drops everything from `offset` on (a torn tail) and syncs.
pub fn truncate(path: &Path, offset: u64) -> Result<(), Error> {
    let f = OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| Error::io(format!("opening {}", path.display()), e))?;
    f.set_len(offset)
        .and_then(|_| f.sync_all())
        .map_err(|e| Error::io(format!("truncating {}", path.display()), e))
}

/// What the writer and its background syncer share.
#[derive(Default)]
struct SyncState {
    /// When the oldest record not yet synced was written.
    dirty_since: Option<Instant>,
    /// A failed background fsync, reported by the next append or sync.
    failed: Option<std::io::Error>,
    stop: bool,
    syncs: u64,
}

struct Shared {
    state: Mutex<SyncState>,
    wake: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, SyncState> {
        // A panic while holding it leaves plain data behind; keep using it.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Fsyncs `file` [`SYNC_DELAY`] after a record made it dirty, until told to stop.
fn syncer(file: File, shared: Arc<Shared>) {
    let mut st = shared.lock();
    loop {
        if st.stop {
            return;
        }
        let Some(since) = st.dirty_since else {
            st = shared.wake.wait(st).unwrap_or_else(|p| p.into_inner());
            continue;
        };
        let due = since + SYNC_DELAY;
        let now = Instant::now();
        if now < due {
            st = shared
                .wake
                .wait_timeout(st, due - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
            continue;
        }
        st.dirty_since = None;
        drop(st);
        let r = file.sync_data();
        st = shared.lock();
        st.syncs += 1;
        if let Err(e) = r {
            st.failed.get_or_insert(e);
        }
    }
}

/// Appends records; each is fsynced within [`SYNC_INTERVAL`] by a background thread.
pub struct JournalWriter {
    file: File,
    path: PathBuf,
    shared: Arc<Shared>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl JournalWriter {
    /// Creates the journal with its first record, atomically: the file appears with that
    /// whole record or not at all.
    pub fn create(path: &Path, meta: &str, payload: &[u8]) -> Result<JournalWriter, Error> {
        super::atomic::write_atomic(path, &frame(meta, payload))?;
        JournalWriter::append_to(path)
    }

    /// Opens an existing journal for appending (after any torn tail was truncated).
    pub fn append_to(path: &Path) -> Result<JournalWriter, Error> {
        let open = |e| Error::io(format!("opening {}", path.display()), e);
        let file = OpenOptions::new().append(true).open(path).map_err(open)?;
        let for_syncer = file.try_clone().map_err(open)?;
        let shared = Arc::new(Shared {
            state: Mutex::new(SyncState::default()),
            wake: Condvar::new(),
        });
        let theirs = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("elevib-journal-sync".into())
            .spawn(move || syncer(for_syncer, theirs))
            .map_err(|e| Error::io("starting the journal's sync thread", e))?;
        Ok(JournalWriter {
            file,
            path: path.to_path_buf(),
            shared,
            thread: Some(thread),
        })
    }

    fn sync_error(&self, e: std::io::Error) -> Error {
        Error::io(format!("syncing {}", self.path.display()), e)
    }

    /// Appends one record in a single write; the background thread syncs it within
    /// [`SYNC_INTERVAL`]. A failed background sync is reported here.
    pub fn append(&mut self, meta: &str, payload: &[u8]) -> Result<(), Error> {
        if let Some(e) = self.shared.lock().failed.take() {
            return Err(self.sync_error(e));
        }
        let bytes = frame(meta, payload);
        if super::failpoint::hit() {
            // A write cut short, as a kill or a full disk leaves it.
            let _ = self.file.write_all(&bytes[..bytes.len() / 2]);
            super::failpoint::crash();
        }
        self.file
            .write_all(&bytes)
            .map_err(|e| Error::io(format!("writing {}", self.path.display()), e))?;
        super::failpoint::point();
        let mut st = self.shared.lock();
        if st.dirty_since.is_none() {
            st.dirty_since = Some(Instant::now());
            self.shared.wake.notify_all();
        }
        Ok(())
    }

    /// Flushes everything written so far to disk, now.
    pub fn sync(&mut self) -> Result<(), Error> {
        let dirty = {
            let mut st = self.shared.lock();
            if let Some(e) = st.failed.take() {
                return Err(self.sync_error(e));
            }
            st.dirty_since.take().is_some()
        };
        if dirty {
            self.file.sync_data().map_err(|e| self.sync_error(e))?;
        }
        Ok(())
    }

    /// Whether records written are still waiting for their fsync.
    pub fn pending(&self) -> bool {
        self.shared.lock().dirty_since.is_some()
    }

    /// How many fsyncs the background thread made.
    pub fn background_syncs(&self) -> u64 {
        self.shared.lock().syncs
    }
}

impl Drop for JournalWriter {
    fn drop(&mut self) {
        self.shared.lock().stop = true;
        self.shared.wake.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(path: &Path) -> (Vec<Record>, Scan) {
        let mut r = JournalReader::open(path).unwrap();
        let mut recs = Vec::new();
        loop {
            match r.next_record().unwrap() {
                Scan::Record(rec) => recs.push(rec),
                other => return (recs, other),
            }
        }
    }

    fn three(path: &Path) -> Vec<u8> {
        let mut w = JournalWriter::create(path, "header", b"h\n").unwrap();
        w.append("rows=2", b"0,a\n1,b\n").unwrap();
        w.append("rows=1", b"2,c\n").unwrap();
        w.sync().unwrap();
        std::fs::read(path).unwrap()
    }

    #[test]
    fn whole_records_read_back_in_order() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("j");
        let bytes = three(&p);
        let (recs, end) = read_all(&p);
        assert_eq!(end, Scan::End);
        let metas: Vec<&str> = recs.iter().map(|r| r.meta.as_str()).collect();
        assert_eq!(metas, ["header", "rows=2", "rows=1"]);
        assert_eq!(recs[1].payload, b"0,a\n1,b\n");
        assert_eq!(
            recs[2].offset as usize + frame("rows=1", b"2,c\n").len(),
            bytes.len()
        );
    }

    #[test]
    fn every_cut_of_the_last_record_is_a_torn_tail_at_its_start() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("j");
        let bytes = three(&p);
        let last = frame("rows=1", b"2,c\n").len();
        let start = bytes.len() - last;
        for cut in start + 1..bytes.len() {
            std::fs::write(&p, &bytes[..cut]).unwrap();
            let (recs, end) = read_all(&p);
            assert_eq!(recs.len(), 2, "cut at {cut}");
            match end {
                Scan::Torn { offset, .. } => assert_eq!(offset as usize, start),
                other => panic!("cut at {cut}: {other:?}"),
            }
        }
        // A cut exactly between records is a clean end.
        std::fs::write(&p, &bytes[..start]).unwrap();
        assert_eq!(read_all(&p).1, Scan::End);
    }

    #[test]
    fn a_changed_byte_in_the_middle_is_damage_not_a_torn_tail() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("j");
        let mut bytes = three(&p);
        let i = bytes.windows(3).position(|w| w == b"1,b").unwrap();
        bytes[i] = b'7';
        std::fs::write(&p, &bytes).unwrap();
        let (recs, end) = read_all(&p);
        assert_eq!(recs.len(), 1);
        assert!(
            matches!(end, Scan::Damaged { ref why, .. } if why.contains("checksum")),
            "{end:?}"
        );
        // The same change in the last record is a torn tail (nothing whole follows).
        let mut bytes = three(&p);
        let n = bytes.len();
        bytes[n - 2] = b'x';
        std::fs::write(&p, &bytes).unwrap();
        assert!(matches!(read_all(&p).1, Scan::Torn { .. }));
    }

    #[test]
    fn a_record_is_synced_within_the_interval_without_another_append() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("j");
        let mut w = JournalWriter::create(&p, "header", b"h\n").unwrap();
        let t0 = Instant::now();
        w.append("rows=1", b"0,a\n").unwrap();
        assert!(w.pending());
        while w.background_syncs() == 0 {
            assert!(
                t0.elapsed() < SYNC_INTERVAL,
                "not synced within the interval"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(!w.pending());
        // Records written while one sync is due share it.
        w.append("rows=1", b"1,b\n").unwrap();
        w.append("rows=1", b"2,c\n").unwrap();
        w.sync().unwrap();
        assert!(!w.pending());
        std::thread::sleep(SYNC_DELAY + Duration::from_millis(100));
        assert_eq!(w.background_syncs(), 1);
    }

    #[test]
    fn truncating_a_torn_tail_lets_appending_continue() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("j");
        let bytes = three(&p);
        std::fs::write(&p, &bytes[..bytes.len() - 3]).unwrap();
        let Scan::Torn { offset, .. } = read_all(&p).1 else {
            panic!("not torn")
        };
        truncate(&p, offset).unwrap();
        let mut w = JournalWriter::append_to(&p).unwrap();
        w.append("rows=1", b"2,c\n").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), bytes);
    }
}
