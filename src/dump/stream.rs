//! Snapshot-at-a-time reading of a dump from any byte stream (a file, a gzip decoder), in
//! memory of about one snapshot: the slice parsers of `text` and `binary` are tried on a
//! buffer that grows (doubling) until a snapshot fits, and consumed bytes are dropped. The
//! results are those of [`super::read_bytes`] on the whole stream: the same snapshots, and the
//! same error at the same byte offset (offsets count decompressed bytes for gzip input).

use super::{binary, detect, text, DumpError, Format, Snapshot};
use std::io::Read;
use std::path::Path;

/// An iterator over the snapshots of a dump stream; after an error it ends.
pub struct Snapshots<R: Read> {
    src: R,
    buf: Vec<u8>,
    start: usize,
    base: u64,
    eof: bool,
    done: bool,
    format: Option<Format>,
    columns: Option<Vec<String>>,
    index: usize,
    last_step: Option<u64>,
    chunk: usize,
    file: Option<std::path::PathBuf>,
    io_error: Option<String>,
}

impl<R: Read> Snapshots<R> {
    /// Read snapshots from `src` (already decompressed); `columns` as in [`super::read_bytes`];
    /// `chunk` is the smallest read [bytes].
    pub fn new(src: R, columns: Option<Vec<String>>, chunk: usize) -> Self {
        Self {
            src,
            buf: vec![],
            start: 0,
            base: 0,
            eof: false,
            done: false,
            format: None,
            columns,
            index: 0,
            last_step: None,
            chunk: chunk.max(1),
            file: None,
            io_error: None,
        }
    }

    /// Byte offset of the next snapshot (in the decompressed stream for gzip input).
    pub fn offset(&self) -> u64 {
        self.base + self.start as u64
    }

    fn error(&mut self, offset: u64, message: String) -> DumpError {
        self.done = true;
        DumpError {
            file: self.file.clone(),
            offset,
            snapshot: self.index,
            last_timestep: self.last_step,
            message,
        }
    }

    /// Read more input: at least `chunk` bytes, and at least as much as is buffered. A read
    /// error ends the input (reported once the buffered snapshots are read).
    fn fill(&mut self) -> Result<(), DumpError> {
        if self.start > 0 {
            self.buf.drain(..self.start);
            self.base += self.start as u64;
            self.start = 0;
        }
        let want = self.chunk.max(self.buf.len());
        let old = self.buf.len();
        self.buf.resize(old + want, 0);
        let mut got = 0;
        while got < want {
            match self.src.read(&mut self.buf[old + got..]) {
                Ok(0) => {
                    self.eof = true;
                    break;
                }
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    // keep what was decoded: its complete snapshots are still read
                    self.eof = true;
                    self.io_error = Some(format!("corrupt or truncated gzip stream: {e}"));
                    break;
                }
            }
        }
        self.buf.truncate(old + got);
        Ok(())
    }
}

impl<R: Read> Iterator for Snapshots<R> {
    type Item = Result<Snapshot, DumpError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        if self.format.is_none() {
            while self.buf.len() < 16 && !self.eof {
                if let Err(e) = self.fill() {
                    return Some(Err(e));
                }
            }
            self.format = Some(detect(&self.buf));
        }
        loop {
            let avail = &self.buf[self.start..];
            let parsed = match self.format {
                Some(Format::Text) => text::parse_one(avail),
                _ => binary::parse_one(avail, self.columns.as_deref()),
            };
            match parsed {
                Ok(Some((s, used))) => {
                    self.start += used;
                    self.index += 1;
                    self.last_step = Some(s.timestep);
                    return Some(Ok(s));
                }
                Ok(None) if self.eof => {
                    self.done = true;
                    let msg = self.io_error.take()?;
                    let at = self.base + self.buf.len() as u64;
                    return Some(Err(self.error(at, msg)));
                }
                Err((off, msg)) if self.eof => {
                    let at = self.base + (self.start + off) as u64;
                    return Some(Err(self.error(at, msg)));
                }
                _ => {
                    if let Err(e) = self.fill() {
                        return Some(Err(e));
                    }
                }
            }
        }
    }
}

/// Open a dump file of any format (text, binary, gzip of either) for snapshot-at-a-time reading.
pub fn open(
    path: &Path,
    columns: Option<Vec<String>>,
) -> Result<Snapshots<Box<dyn Read>>, DumpError> {
    let fail = |e: std::io::Error| DumpError {
        file: Some(path.to_path_buf()),
        offset: 0,
        snapshot: 0,
        last_timestep: None,
        message: format!("cannot read: {e}"),
    };
    let mut f = std::fs::File::open(path).map_err(fail)?;
    let mut magic = [0u8; 2];
    let n = f.read(&mut magic).map_err(fail)?;
    let f = std::fs::File::open(path).map_err(fail)?;
    let src: Box<dyn Read> = if n == 2 && magic == [0x1f, 0x8b] {
        Box::new(flate2::read::MultiGzDecoder::new(std::io::BufReader::new(
            f,
        )))
    } else {
        Box::new(f)
    };
    let mut s = Snapshots::new(src, columns, 1 << 20);
    s.file = Some(path.to_path_buf());
    Ok(s)
}
