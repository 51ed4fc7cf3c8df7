//! The file under an MCAP writer: counts what reached the file and, when asked, syncs it to
//! the disk each time the writer flushes (once per closed chunk).

use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// A buffered file that counts the bytes written through it.
#[derive(Debug)]
pub(crate) struct FileSink {
    file: BufWriter<File>,
    written: Arc<AtomicU64>,
    sync: bool,
}

impl FileSink {
    /// A sink over `file`; `written` is shared with whoever watches the size.
    pub(crate) fn new(file: File, written: Arc<AtomicU64>, sync: bool) -> Self {
        Self { file: BufWriter::with_capacity(256 << 10, file), written, sync }
    }
}

impl Write for FileSink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.file.write(buf)?;
        self.written.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()?;
        if self.sync {
            self.file.get_ref().sync_data()?;
        }
        Ok(())
    }
}

impl Seek for FileSink {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos)
    }
}
