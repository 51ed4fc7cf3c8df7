//! Splitting a byte stream (a serial port, UDP datagrams) into lines, with a length limit.

/// Collects bytes into lines ended by CR, LF or both; a line longer than the limit is
/// dropped whole (up to its end) and reported once, so a stream without line ends cannot
/// grow memory.
#[derive(Debug, Clone)]
pub struct LineSplitter {
    buf: Vec<u8>,
    max_len: usize,
    overlong: bool,
}

/// One piece of a stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece<'a> {
    /// A complete line, without its CR/LF (never empty).
    Line(&'a [u8]),
    /// A line that exceeded the limit and was dropped.
    Overlong,
}

impl LineSplitter {
    /// A splitter for lines of at most `max_len` bytes (without CR/LF).
    pub fn new(max_len: usize) -> Self {
        Self { buf: Vec::with_capacity(max_len.min(4096)), max_len, overlong: false }
    }

    /// Feed `bytes`; `on_piece` gets every line completed (and every overlong one dropped).
    pub fn push(&mut self, bytes: &[u8], mut on_piece: impl FnMut(Piece<'_>)) {
        for &b in bytes {
            if b == b'\r' || b == b'\n' {
                if self.overlong {
                    on_piece(Piece::Overlong);
                } else if !self.buf.is_empty() {
                    on_piece(Piece::Line(&self.buf));
                }
                self.buf.clear();
                self.overlong = false;
            } else if self.overlong {
                // Skipping to the end of the overlong line.
            } else if self.buf.len() >= self.max_len {
                self.buf.clear();
                self.overlong = true;
            } else {
                self.buf.push(b);
            }
        }
    }

    /// End of input (a datagram's end): a pending unterminated line is handed out.
    pub fn finish(&mut self, mut on_piece: impl FnMut(Piece<'_>)) {
        self.push(b"\n", &mut on_piece);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(chunks: &[&[u8]], max: usize) -> Vec<Result<String, ()>> {
        let mut s = LineSplitter::new(max);
        let mut out = Vec::new();
        for c in chunks {
            s.push(c, |p| {
                out.push(match p {
                    Piece::Line(l) => Ok(String::from_utf8_lossy(l).into_owned()),
                    Piece::Overlong => Err(()),
                })
            });
        }
        out
    }

    #[test]
    fn cr_lf_and_both_end_lines_across_chunks() {
        assert_eq!(
            split(&[b"$A*00\r\n$B", b"*00\n$C*00\r\r\n"], 64),
            [Ok("$A*00".into()), Ok("$B*00".into()), Ok("$C*00".into())]
        );
    }

    #[test]
    fn overlong_lines_are_dropped_and_reported_once() {
        assert_eq!(split(&[b"0123456789", b"abc\nok\n"], 8), [Err(()), Ok("ok".into())]);
        // Exactly the limit is fine.
        assert_eq!(split(&[b"01234567\n"], 8), [Ok("01234567".into())]);
    }
}
