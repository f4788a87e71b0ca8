//! Golden image of the lab scene through `tilelight::golden`, the helper
//! other crates' tests call (FLIP mean ≤ 0.005, p99 ≤ 0.05). The reference is
//! `tests/golden/lab_320x180.png`; TILELIGHT_BLESS=1 writes it. Also: the
//! comparison fails on perturbed images, a missing golden fails unless
//! blessed, and a mismatch writes the actual and difference images beside it.

mod common;

use common::render;
use tilelight::golden::{self, GoldenError, Outcome, Tolerance};
use tilelight::{builtin, RenderSettings};

#[test]
fn lab_golden() {
    let golden = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/lab_320x180.png");
    golden::assert_golden(&builtin::lab(), RenderSettings::default(), 320, 180, golden);
}

/// The comparison can fail: a perturbed copy of the render must not pass.
#[test]
fn perturbed_image_fails_the_comparison() {
    let r = render(&builtin::lab(), RenderSettings::default(), 320, 180);
    let t = Tolerance::default();
    let (same, _) = golden::flip(&r.png, &r.png);
    assert!(same.within(&t) && same.mean == 0.0, "an image must match itself: {same:?}");

    // A spot light that went missing: a bright patch darkened.
    let mut patch = r.png.clone();
    for y in 110..150 {
        for x in 50..110 {
            let p = patch.get_pixel_mut(x, y);
            for c in 0..3 {
                p[c] /= 2;
            }
        }
    }
    let (s, _) = golden::flip(&r.png, &patch);
    println!("darkened patch: {s:?}");
    assert!(!s.within(&t), "a darkened patch passed: {s:?}");

    // A colour shift over the whole frame (e.g. a wrong tonemap).
    let mut shifted = r.png.clone();
    for p in shifted.pixels_mut() {
        p[0] = p[0].saturating_add(12);
    }
    let (s, _) = golden::flip(&r.png, &shifted);
    println!("red shift: {s:?}");
    assert!(!s.within(&t), "a colour shift passed: {s:?}");

    // Through `check`: missing fails, bless writes, a mismatch writes its two images beside the golden.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden-check");
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.join("lab.png");
    assert!(matches!(golden::check(&path, &r.png, t, false), Err(GoldenError::Missing { .. })));
    assert_eq!(golden::check(&path, &r.png, t, true).unwrap(), Outcome::Blessed(path.clone()));
    assert!(matches!(golden::check(&path, &r.png, t, false), Ok(Outcome::Matched(s)) if s.mean == 0.0));
    match golden::check(&path, &patch, t, false) {
        Err(GoldenError::Mismatch { actual, difference, .. }) => {
            assert_eq!(
                (actual.clone(), difference.clone()),
                (dir.join("lab-actual.png"), dir.join("lab-difference.png"))
            );
            assert_eq!(image::open(&actual).unwrap().to_rgba8(), patch);
            assert_eq!(image::open(&difference).unwrap().to_rgb8().dimensions(), (320, 180));
        }
        other => panic!("a darkened patch: {other:?}"),
    }
}
