//! Bytes of an NMEA stream through the line splitter and the core, fixes to the callback.

use std::sync::Arc;

use glide_params::Datum;

use super::{OnFix, SourceStats};
use crate::config::PoseSourceConfig;
use crate::fuse::PoseSourceCore;
use crate::lines::{LineSplitter, Piece};

pub(super) struct NmeaStream {
    core: PoseSourceCore,
    splitter: LineSplitter,
    stats: Arc<SourceStats>,
    on_fix: OnFix,
}

impl NmeaStream {
    pub(super) fn new(cfg: &PoseSourceConfig, datum: &Datum, stats: Arc<SourceStats>, on_fix: OnFix) -> Self {
        Self { core: PoseSourceCore::new(cfg, datum), splitter: LineSplitter::new(cfg.max_line_bytes), stats, on_fix }
    }

    /// Bytes received at `now_us`; `end` when they end a datagram (a line need not end in
    /// CR/LF there).
    pub(super) fn feed(&mut self, bytes: &[u8], now_us: u64, end: bool) {
        let core = &mut self.core;
        let mut fixes = Vec::new();
        let mut handle = |p: Piece<'_>| match p {
            Piece::Line(l) => fixes.extend(core.on_line(l, now_us)),
            Piece::Overlong => core.count_overlong(0),
        };
        self.splitter.push(bytes, &mut handle);
        if end {
            self.splitter.finish(&mut handle);
        }
        self.stats.store_nmea(&self.core.counters());
        for f in fixes {
            (self.on_fix)(f);
        }
    }
}
