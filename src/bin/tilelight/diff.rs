//! `tilelight diff A B`: two PNGs by FLIP, or two EXRs by absolute and
//! relative error and PSNR, with a difference image; the exit code says
//! within (0), outside (1) or bad input (2: unreadable, mismatched, a
//! tolerance of the other kind, an unwritable --out; clap's own errors exit 2
//! too), for a CI step.

use std::path::{Path, PathBuf};

use tilelight::golden::{self, Tolerance};

#[derive(clap::Args)]
pub struct DiffArgs {
    /// The reference image (PNG, as displayed, or EXR, linear HDR).
    reference: PathBuf,
    /// The image to compare with it (the same kind and size).
    actual: PathBuf,
    /// PNG: the largest mean FLIP allowed (default 0.005, the project's goldens').
    #[arg(long)]
    flip_mean: Option<f32>,
    /// PNG: the largest 99th-percentile FLIP allowed (default 0.05).
    #[arg(long)]
    flip_p99: Option<f32>,
    /// EXR: the largest |a − b| allowed in any channel (default: no absolute bound).
    #[arg(long)]
    max_abs: Option<f64>,
    /// EXR: the largest |a − b| / (1 + |reference|) allowed (default 1e-4: tests/backends.rs's
    /// bound between Vulkan and GL).
    #[arg(long)]
    max_rel: Option<f64>,
    /// Writes the difference image here (FLIP's map for PNGs; for EXRs |a − b| scaled to
    /// white, red where a value is not finite).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// What the process exits with.
pub const WITHIN: i32 = 0;
pub const OUTSIDE: i32 = 1;
pub const BAD_INPUT: i32 = 2;

enum Kind {
    Png,
    Exr,
}

fn kind(path: &Path) -> Result<Kind, String> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(Kind::Png),
        Some("exr") => Ok(Kind::Exr),
        _ => Err(format!("{}: not a .png or .exr file", path.display())),
    }
}

fn open(path: &Path) -> Result<image::DynamicImage, String> {
    image::open(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Runs the comparison; returns the exit code (messages on stdout, problems on stderr).
pub fn run(a: &DiffArgs) -> i32 {
    match compare(a) {
        Ok(true) => WITHIN,
        Ok(false) => OUTSIDE,
        Err(e) => {
            eprintln!("tilelight diff: {e}");
            BAD_INPUT
        }
    }
}

fn compare(a: &DiffArgs) -> Result<bool, String> {
    let (ka, kb) = (kind(&a.reference)?, kind(&a.actual)?);
    let (ia, ib) = (open(&a.reference)?, open(&a.actual)?);
    let (sa, sb) = ((ia.width(), ia.height()), (ib.width(), ib.height()));
    if sa != sb {
        return Err(format!(
            "{} is {}×{} but {} is {}×{}",
            a.reference.display(),
            sa.0,
            sa.1,
            a.actual.display(),
            sb.0,
            sb.1
        ));
    }
    let limits = [a.flip_mean.map(f64::from), a.flip_p99.map(f64::from), a.max_abs, a.max_rel];
    if let Some(v) = limits.into_iter().flatten().find(|v| v.is_nan() || *v < 0.0) {
        return Err(format!("a tolerance must be a number ≥ 0, got {v}"));
    }
    let (within, diff) = match (ka, kb) {
        (Kind::Png, Kind::Png) => {
            if a.max_abs.is_some() || a.max_rel.is_some() {
                return Err("--max-abs and --max-rel are for EXRs; PNGs take --flip-mean and --flip-p99".into());
            }
            let d = Tolerance::default();
            let t =
                Tolerance { flip_mean: a.flip_mean.unwrap_or(d.flip_mean), flip_p99: a.flip_p99.unwrap_or(d.flip_p99) };
            let (s, diff) = golden::flip(&ia.to_rgba8(), &ib.to_rgba8());
            let within = s.within(&t);
            println!(
                "FLIP mean {:.5} (limit {:.5}), p99 {:.5} (limit {:.5}): {}",
                s.mean,
                t.flip_mean,
                s.p99,
                t.flip_p99,
                if within { "within" } else { "OUTSIDE" }
            );
            (within, diff)
        }
        (Kind::Exr, Kind::Exr) => {
            if a.flip_mean.is_some() || a.flip_p99.is_some() {
                return Err("--flip-mean and --flip-p99 are for PNGs; EXRs take --max-abs and --max-rel".into());
            }
            let (max_abs, max_rel) = (a.max_abs.unwrap_or(f64::INFINITY), a.max_rel.unwrap_or(1e-4));
            let (s, diff) = golden::hdr_diff(&ia.to_rgba32f(), &ib.to_rgba32f());
            let within = s.within(max_abs, max_rel);
            let limit = |v: f64| if v.is_finite() { format!("{v:.3e}") } else { "none".into() };
            println!(
                "max abs {:.3e} (limit {}), max |a − b|/(1 + |ref|) {:.3e} (limit {}), worst at ({}, {}), PSNR {:.1} dB, \
                 {} non-finite pixels: {}",
                s.max_abs,
                limit(max_abs),
                s.max_rel,
                limit(max_rel),
                s.worst.0,
                s.worst.1,
                s.psnr,
                s.non_finite,
                if within { "within" } else { "OUTSIDE" }
            );
            (within, diff)
        }
        _ => {
            return Err(format!(
                "{} and {} are of different kinds (a PNG and an EXR): compare like with like",
                a.reference.display(),
                a.actual.display()
            ))
        }
    };
    if let Some(out) = &a.out {
        diff.save(out).map_err(|e| format!("{}: {e}", out.display()))?;
        println!("wrote {}", out.display());
    }
    Ok(within)
}
