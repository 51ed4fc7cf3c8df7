//! A small benchmark harness: collect samples, take percentiles, print one JSON line.
//!
//! Every benchmark in `benches/` measures its subject and a baseline in the same run and
//! reports ratios, which hold on noisy machines where absolute times do not.

#![warn(missing_docs, unreachable_pub)]

use std::time::{Duration, Instant};

/// Timing samples of one measured operation.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    nanos: Vec<u64>,
}

impl Samples {
    /// Room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        Self { nanos: Vec::with_capacity(n) }
    }

    /// Add one sample.
    pub fn push(&mut self, d: Duration) {
        self.nanos.push(d.as_nanos().min(u128::from(u64::MAX)) as u64);
    }

    /// Time `f` once and add the sample; returns what `f` returned.
    pub fn time<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let out = f();
        self.push(t0.elapsed());
        out
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.nanos.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.nanos.is_empty()
    }

    /// The `q` quantile (0..=1), microseconds (nearest rank). 0 when empty.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.nanos.is_empty() {
            return 0.0;
        }
        let mut v = self.nanos.clone();
        v.sort_unstable();
        let rank = ((q.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize).clamp(1, v.len());
        v[rank - 1] as f64 / 1000.0
    }

    /// Mean, microseconds.
    pub fn mean_us(&self) -> f64 {
        if self.nanos.is_empty() {
            return 0.0;
        }
        self.nanos.iter().map(|&n| n as f64).sum::<f64>() / self.nanos.len() as f64 / 1000.0
    }

    /// `{"p50_us":…, "p95_us":…, "p99_us":…, "mean_us":…, "n":…}`.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "p50_us": round3(self.quantile_us(0.50)),
            "p95_us": round3(self.quantile_us(0.95)),
            "p99_us": round3(self.quantile_us(0.99)),
            "mean_us": round3(self.mean_us()),
            "n": self.len(),
        })
    }
}

/// Round to three decimals, for readable JSON.
pub fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Print the benchmark's one machine-readable summary line, `{"bench": name, ...fields}`,
/// and write it with the machine, the UTC date and the commit to `bench/results/NAME.json`
/// (the file the READMEs point at; a failure to write is reported, not fatal).
pub fn print_summary(name: &str, mut fields: serde_json::Value) {
    if let Some(map) = fields.as_object_mut() {
        map.insert("bench".into(), serde_json::Value::String(name.into()));
    }
    println!("{fields}");
    let record = serde_json::json!({
        "bench": name,
        "machine": machine(),
        "date_utc": date_utc(std::time::SystemTime::now()),
        "commit": commit(),
        "summary": fields,
    });
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let path = dir.join(format!("{name}.json"));
    let text = serde_json::to_string_pretty(&record).unwrap_or_default() + "\n";
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, text)) {
        eprintln!("warning: {} not written: {e}", path.display());
    }
}

/// The machine: CPU model, logical cores, OS and architecture.
fn machine() -> serde_json::Value {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map_or("unknown", str::trim)
        .to_string();
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    serde_json::json!({
        "cpu": model,
        "cores": cores,
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
    })
}

/// The checkout's commit, with `+dirty` when the tree has uncommitted changes.
fn commit() -> Option<String> {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let head = git(&["rev-parse", "HEAD"])?;
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    Some(if dirty { format!("{head}+dirty") } else { head })
}

/// `t` as an ISO 8601 UTC date and time, to the second.
pub fn date_utc(t: std::time::SystemTime) -> String {
    let secs = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// Run `trial` on every generated world of world seeds `from..=to`, both difficulties, on
/// `threads` worker threads, and return what each call returned, in no particular order
/// (sort by what the items carry); and the wall time, seconds. Each world and its truth
/// grid are built once, for every trial `trial` runs on it.
pub fn world_sweep<T: Send>(
    from: u64,
    to: u64,
    threads: usize,
    trial: &(dyn Fn(glide_sim::Difficulty, u64, &glide_sim::World, &glide_sim::TruthGrid) -> Vec<T> + Sync),
) -> (Vec<T>, f64) {
    use glide_sim::Difficulty;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let items: Vec<(Difficulty, u64)> =
        Difficulty::ALL.iter().flat_map(|&d| (from..=to).map(move |s| (d, s))).collect();
    let next = AtomicUsize::new(0);
    let out = std::sync::Mutex::new(Vec::new());
    let t0 = Instant::now();
    std::thread::scope(|sc| {
        for _ in 0..threads {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(d, seed)) = items.get(i) else { break };
                let world = glide_sim::generate(d, seed).world;
                let truth = glide_sim::TruthGrid::new(&world, 0.5);
                let got = trial(d, seed, &world, &truth);
                out.lock().unwrap_or_else(|p| p.into_inner()).extend(got);
            });
        }
    });
    (out.into_inner().unwrap_or_else(|p| p.into_inner()), t0.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    #[test]
    fn dates_are_utc_civil_dates() {
        use std::time::{Duration, UNIX_EPOCH};
        assert_eq!(super::date_utc(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        assert_eq!(super::date_utc(UNIX_EPOCH + Duration::from_secs(951_782_400)), "2000-02-29T00:00:00Z");
        assert_eq!(super::date_utc(UNIX_EPOCH + Duration::from_secs(1_797_478_861)), "2026-12-17T03:41:01Z");
    }

    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let mut s = Samples::default();
        for us in 1..=100u64 {
            s.push(Duration::from_micros(us));
        }
        assert_eq!(s.quantile_us(0.5), 50.0);
        assert_eq!(s.quantile_us(0.99), 99.0);
        assert_eq!(s.quantile_us(1.0), 100.0);
        assert!((s.mean_us() - 50.5).abs() < 1e-9);
    }
}
