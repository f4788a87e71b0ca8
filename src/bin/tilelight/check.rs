//! `tilelight check-dump DIR`: a tiled frame's dump (`render --dump`) checked
//! from its files alone: every list holds the exact set of its tile (the
//! lights reaching a covered pixel) or cluster (the lights reaching its
//! volume), ascending, naming only point and spot lights; exit 0 when it
//! does, 1 when a light is missing or a list is malformed, 2 on a dump that
//! cannot be read.

use std::path::PathBuf;

use tilelight::low_level::binning::check_dump;

#[derive(clap::Args)]
pub struct CheckArgs {
    /// The folder `render --dump` wrote (a tiled frame of one batch of lights).
    dir: PathBuf,
}

pub fn run(a: &CheckArgs) -> i32 {
    let check = match check_dump(&a.dir) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("tilelight check-dump: {e}");
            return 2;
        }
    };
    println!("{}", check.summary());
    for (cell, light) in check.missing.iter().take(10) {
        println!("missing: cell {cell} lacks light {light} (scene.json's `lights` index)");
    }
    for cell in check.malformed.iter().take(10) {
        println!("malformed: cell {cell}'s list is not strictly ascending or names a light that is not point or spot");
    }
    if check.missing.is_empty() && check.malformed.is_empty() {
        0
    } else {
        1
    }
}
