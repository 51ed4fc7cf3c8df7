//! `glide detect --model M --image FILE [--json] [--out annotated.png]`: run the detector
//! on one PNG or JPEG and print what it found, or draw it — how a user checks a model
//! (a fine-tuned YOLO11 / YOLOv8 export) before flying it.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use glide_detection::{DetectionConfig, Detector, FrameRef, LabelledDetection, Provider};
use glide_messages::shm::PixelFormat;
use serde::Serialize;

/// Arguments of `glide detect`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The ONNX model (a YOLOv8 / YOLO11 detect export).
    #[arg(long)]
    model: PathBuf,
    /// The image, PNG or JPEG.
    #[arg(long)]
    image: PathBuf,
    /// Print JSON instead of lines.
    #[arg(long)]
    json: bool,
    /// Also write the image with the boxes drawn (PNG).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The ONNX Runtime library (default: ORT_DYLIB_PATH, else the one scripts/setup installed).
    #[arg(long)]
    library: Option<PathBuf>,
    /// Score threshold.
    #[arg(long, default_value_t = 0.25)]
    score: f32,
    /// IoU threshold of the class-aware NMS.
    #[arg(long, default_value_t = 0.7)]
    iou: f32,
    /// Execution provider (falls back to the CPU when not available).
    #[arg(long, value_enum, default_value_t = ProviderArg::Cpu)]
    provider: ProviderArg,
    /// ONNX Runtime intra-op threads.
    #[arg(long, default_value_t = 1)]
    threads: u32,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ProviderArg {
    Cpu,
    Cuda,
    Tensorrt,
}

#[derive(Serialize)]
struct Found<'a> {
    class: &'a str,
    index: u16,
    score: f32,
    #[serde(rename = "box")]
    bbox: [f32; 4],
}

#[derive(Serialize)]
struct Report<'a> {
    model: String,
    sha256: &'a str,
    input_size: u32,
    provider: &'static str,
    image: String,
    width: u32,
    height: u32,
    times_ms: Times,
    detections: Vec<Found<'a>>,
}

#[derive(Serialize)]
struct Times {
    preprocess: f64,
    inference: f64,
    postprocess: f64,
}

pub(crate) fn main(args: Args) -> ExitCode {
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), String> {
    let img = image::open(&args.image).map_err(|e| format!("reading {}: {e}", args.image.display()))?.to_rgb8();
    let (width, height) = img.dimensions();
    let cfg = DetectionConfig {
        enabled: true,
        model: args.model.clone(),
        library: args.library.clone().unwrap_or_default(),
        score_threshold: args.score,
        iou_threshold: args.iou,
        intra_threads: args.threads.max(1),
        provider: match args.provider {
            ProviderArg::Cpu => Provider::Cpu,
            ProviderArg::Cuda => Provider::Cuda,
            ProviderArg::Tensorrt => Provider::Tensorrt,
        },
        ..DetectionConfig::default()
    };
    // Every class counts here: the vehicle's class map does not filter what is printed.
    let mut det = Detector::load(&cfg, &Default::default()).map_err(|e| e.to_string())?;
    let frame = FrameRef { width, height, stride: width * 3, format: PixelFormat::Rgb8, bytes: img.as_raw() };
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    let t0 = Instant::now();
    det.preprocess(&frame).map_err(|e| e.to_string())?;
    let t1 = Instant::now();
    det.infer().map_err(|e| e.to_string())?;
    let t2 = Instant::now();
    let mut found: Vec<LabelledDetection> = Vec::new();
    det.postprocess_labelled(&mut found).map_err(|e| e.to_string())?;
    let t3 = Instant::now();
    let m = det.model();
    let name = |c: u16| m.names.get(usize::from(c)).map_or("?", String::as_str);
    let report = Report {
        model: m.path.display().to_string(),
        sha256: &m.sha256,
        input_size: m.input_size,
        provider: det.provider().as_str(),
        image: args.image.display().to_string(),
        width,
        height,
        times_ms: Times { preprocess: ms(t0, t1), inference: ms(t1, t2), postprocess: ms(t2, t3) },
        detections: found
            .iter()
            .map(|d| Found { class: name(d.class), index: d.class, score: d.score, bbox: d.bbox })
            .collect(),
    };
    if args.json {
        println!("{}", serde_json::to_string(&report).map_err(|e| e.to_string())?);
    } else {
        print_lines(&report);
    }
    if let Some(out) = &args.out {
        let png = crate::png::overlay_png(img.as_raw(), width, height, &overlay(&report))
            .map_err(|e| format!("drawing {}: {e}", out.display()))?;
        std::fs::write(out, png).map_err(|e| format!("writing {}: {e}", out.display()))?;
        if !args.json {
            println!("wrote {}", out.display());
        }
    }
    Ok(())
}

fn print_lines(r: &Report<'_>) {
    let t = &r.times_ms;
    println!(
        "model {} (sha256 {}, {} px input, {})",
        r.model,
        r.sha256.get(..12).unwrap_or(r.sha256),
        r.input_size,
        r.provider
    );
    println!(
        "image {} ({}x{}): {} detections; preprocess {:.1} ms, inference {:.1} ms, postprocess {:.1} ms",
        r.image,
        r.width,
        r.height,
        r.detections.len(),
        t.preprocess,
        t.inference,
        t.postprocess
    );
    for d in &r.detections {
        let b = d.bbox;
        println!("  {:<16} {:.2}  [{:.0}, {:.0}, {:.0}, {:.0}]", d.class, d.score, b[0], b[1], b[2], b[3]);
    }
}

/// The boxes and their labels as an SVG over the image.
fn overlay(r: &Report<'_>) -> String {
    const COLOURS: [&str; 6] = ["#ff3b30", "#34c759", "#0a84ff", "#ffcc00", "#af52de", "#ff9500"];
    let stroke = (r.width.max(r.height) as f32 / 400.0).max(1.5);
    let font = stroke * 7.0;
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = r.width,
        h = r.height
    );
    for d in &r.detections {
        let c = COLOURS[usize::from(d.index) % COLOURS.len()];
        let [x1, y1, x2, y2] = d.bbox;
        svg.push_str(&format!(
            r#"<rect x="{x1}" y="{y1}" width="{}" height="{}" fill="none" stroke="{c}" stroke-width="{stroke}"/>"#,
            x2 - x1,
            y2 - y1
        ));
        let label: String = d.class.chars().filter(|ch| ch.is_alphanumeric() || "-_ ".contains(*ch)).collect();
        svg.push_str(&format!(
            r#"<text x="{x1}" y="{}" font-family="sans-serif" font-size="{font}" fill="{c}">{label} {:.2}</text>"#,
            (y1 - stroke).max(font),
            d.score
        ));
    }
    svg.push_str("</svg>");
    svg
}
