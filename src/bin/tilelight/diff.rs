//! `tilelight diff A B`: two PNGs by FLIP, or two EXRs by absolute error and
//! PSNR, with a difference image; the exit code says within (0), outside (1)
//! or unreadable / mismatched (2), for a CI step.

use std::path::{Path, PathBuf};

use tilelight::golden::{self, Tolerance};

#[derive(clap::Args)]
pub struct DiffArgs {
    /// The reference image (PNG, as displayed, or EXR, linear HDR).
    reference: PathBuf,
    /// The image to compare with it (the same kind and size).
    actual: PathBuf,
    /// PNG: the largest mean FLIP allowed.
    #[arg(long, default_value_t = Tolerance::default().flip_mean)]
    flip_mean: f32,
    /// PNG: the largest 99th-percentile FLIP allowed.
    #[arg(long, default_value_t = Tolerance::default().flip_p99)]
    flip_p99: f32,
    /// EXR: the largest absolute difference allowed in any channel (1e-4 covers Vulkan against GL, measured).
    #[arg(long, default_value_t = 1e-4)]
    max_abs: f64,
    /// Writes the difference image here (FLIP's map for PNGs, |a − b| scaled to white for EXRs).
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
    let (within, diff) = match (ka, kb) {
        (Kind::Png, Kind::Png) => {
            let t = Tolerance { flip_mean: a.flip_mean, flip_p99: a.flip_p99 };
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
            let (s, diff) = golden::hdr_diff(&ia.to_rgba32f(), &ib.to_rgba32f());
            let within = s.max_abs <= a.max_abs;
            println!(
                "max abs {:.3e} at ({}, {}) (limit {:.3e}), max relative {:.3e}, PSNR {:.1} dB: {}",
                s.max_abs,
                s.worst.0,
                s.worst.1,
                a.max_abs,
                s.max_rel,
                s.psnr,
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
