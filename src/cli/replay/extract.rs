//! `glide replay FILE --extract FROM..TO`: a self-contained slice of a recording that
//! `glide replay` replays on its own.
//!
//! The slice holds the file's metadata records (and a `glide.slice` record saying where it
//! comes from), the flow's setup, the last keyframe at or before FROM, and every core-input
//! record written after that keyframe whose log time is at most TO. A replay of the slice
//! starts from the keyframe's state instead of a fresh flow. When FROM lies before the
//! first keyframe, the slice starts at the setup (the state at 0 s) and holds every core
//! input up to TO. A live vehicle's recording has no keyframes of the whole flow: its slice
//! holds the setup and every core input from FROM to TO (the seconds since the vehicle's
//! recorder started), and its replay takes each core up at its first node keyframe or start
//! in the slice. Views are left out.

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use glide_recorder::read::Recording;
use glide_recorder::{codec, metadata, ChannelSpec, FileMetadata, Recorder, RecorderConfig};
use glide_sim::record::Keyframe;

use crate::recording::ugv::{KEYFRAME_TOPIC, SETUP_TOPIC};
use crate::recording::writer::SIM_EPOCH_UTC_NS;

/// A span of mission time, seconds of simulated time from the mission's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MissionSpan {
    /// From, seconds.
    pub(crate) from_s: f64,
    /// To, seconds (at least `from_s`).
    pub(crate) to_s: f64,
}

impl MissionSpan {
    /// The span in microseconds.
    fn micros(&self) -> RangeInclusive<u64> {
        let us = |s: f64| (s * 1e6).round() as u64;
        us(self.from_s)..=us(self.to_s)
    }
}

/// `FROM..TO` in seconds, e.g. `42.5..60`: both finite, not negative, FROM at most TO.
pub(crate) fn parse_span(text: &str) -> Result<MissionSpan, String> {
    let (from, to) = text
        .split_once("..")
        .ok_or_else(|| format!("`{text}` is not FROM..TO (seconds of mission time, e.g. 42.5..60)"))?;
    let seconds = |part: &str, which: &str| match part.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("{which} `{part}` is not a number of seconds (0 or more)")),
    };
    let (from_s, to_s) = (seconds(from, "FROM")?, seconds(to, "TO")?);
    if from_s > to_s {
        return Err(format!("FROM {from_s} s is after TO {to_s} s"));
    }
    Ok(MissionSpan { from_s, to_s })
}

/// Where a slice goes when `--out` is not given: beside `input`, named after it and the
/// span (`sim.mcap`, `42.5..60` → `sim-42.5s-60s.mcap`).
pub(crate) fn default_out(input: &Path, span: MissionSpan) -> PathBuf {
    let stem = input.file_stem().map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    input.with_file_name(format!("{stem}-{}s-{}s.mcap", span.from_s, span.to_s))
}

/// What a slice holds, for the caller's summary.
#[derive(Debug)]
pub(crate) struct Slice {
    /// Where it starts: the keyframe's time, microseconds (`None`: the setup, at 0).
    pub(crate) keyframe_t_us: Option<u64>,
    /// A live vehicle's slice: each core starts at its first node keyframe or start in it.
    pub(crate) per_core: bool,
    /// Core-input records after the setup and the keyframe.
    pub(crate) records: u64,
}

/// Write the slice of `recording` over `span` to `out` (see the module docs). `source`
/// names the recording in the slice's `glide.slice` record.
pub(crate) fn extract(recording: &Recording, source: &Path, span: MissionSpan, out: &Path) -> Result<Slice, String> {
    let epoch_ns = recording
        .metadata(metadata::CLOCK)
        .and_then(|m| m.get("epoch_utc_ns"))
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(SIM_EPOCH_UTC_NS);
    let t_us = |log_time_ns: u64| log_time_ns.saturating_sub(epoch_ns) / 1000;
    let range = span.micros();
    let setup_ch = recording.channel(SETUP_TOPIC).ok_or_else(|| format!("no {SETUP_TOPIC} message"))?;
    let setup =
        recording.messages.iter().position(|m| m.channel == setup_ch).ok_or(format!("no {SETUP_TOPIC} message"))?;
    if recording.messages.last().is_some_and(|m| t_us(m.log_time_ns) < *range.start()) {
        let end = recording.messages.last().map_or(0, |m| t_us(m.log_time_ns));
        return Err(format!("the recording ends at {:.3} s, before FROM {} s", end as f64 * 1e-6, span.from_s));
    }
    // The last keyframe at or before FROM: where the slice starts.
    let mut start: Option<(usize, u64)> = None;
    if let Some(kf_ch) = recording.channel(KEYFRAME_TOPIC) {
        for (i, m) in recording.messages.iter().enumerate().filter(|(_, m)| m.channel == kf_ch) {
            let kf: Keyframe = codec::decode(&m.data).map_err(|e| format!("{KEYFRAME_TOPIC} message {i}: {e}"))?;
            if kf.t_us > *range.start() {
                break;
            }
            start = Some((i, kf.t_us));
        }
    }

    let mut meta = FileMetadata::default();
    for (name, entries) in &recording.metadata {
        meta = meta.record(name, entries.clone());
    }
    let keyframe_s = start.map_or(0.0, |(_, t)| t as f64 * 1e-6).to_string();
    let source_name = source.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    meta = meta.record(
        metadata::SLICE,
        [
            ("source", source_name),
            ("from_s", span.from_s.to_string()),
            ("to_s", span.to_s.to_string()),
            ("keyframe_s", keyframe_s),
        ],
    );
    let cfg = RecorderConfig { sync_chunks: false, ..RecorderConfig::default() };
    let mut rec = Recorder::single_file(out, cfg, meta).map_err(|e| e.to_string())?;
    // The recording's core-input channels, in its order (views are left out).
    let channels: Vec<_> = recording
        .channels
        .iter()
        .map(|c| {
            (c.message_encoding == codec::MESSAGE_ENCODING)
                .then(|| rec.channel(ChannelSpec::core_input(c.topic.clone(), &c.schema_name)))
        })
        .collect();
    let mut write = |i: usize| -> Result<(), String> {
        let m = &recording.messages[i];
        match channels[m.channel] {
            Some(ch) => rec.write(m.log_time_ns, ch, &m.data).map(|_| ()).map_err(|e| e.to_string()),
            None => Ok(()),
        }
    };
    write(setup)?;
    let live = super::is_live(recording);
    let first = match start {
        Some((i, _)) => {
            write(i)?;
            i + 1
        }
        None if live => recording.messages.iter().position(|m| t_us(m.log_time_ns) >= *range.start()).unwrap_or(0),
        None => 0,
    };
    let mut records = 0;
    for i in first..recording.messages.len() {
        let m = &recording.messages[i];
        if i == setup || channels[m.channel].is_none() || t_us(m.log_time_ns) > *range.end() {
            continue;
        }
        write(i)?;
        records += 1;
    }
    rec.finish().map_err(|e| e.to_string())?;
    Ok(Slice { keyframe_t_us: start.map(|(_, t)| t), per_core: live && start.is_none(), records })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_is_two_ordered_non_negative_seconds() {
        assert_eq!(parse_span("42.5..60"), Ok(MissionSpan { from_s: 42.5, to_s: 60.0 }));
        assert_eq!(parse_span(" 0 .. 0 "), Ok(MissionSpan { from_s: 0.0, to_s: 0.0 }));
        for bad in ["60..42.5", "42.5", "a..3", "-1..3", "1..inf", "1..NaN", "..3", "1.."] {
            assert!(parse_span(bad).is_err(), "{bad}");
        }
        let out = default_out(Path::new("/tmp/x/sim.mcap"), MissionSpan { from_s: 42.5, to_s: 60.0 });
        assert_eq!(out, Path::new("/tmp/x/sim-42.5s-60s.mcap"));
    }
}
