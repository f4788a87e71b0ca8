//! Golden image of the lab scene, compared with FLIP (nv-flip). The
//! reference is `tests/golden/lab_320x180.png`; TILELIGHT_BLESS=1 writes it.

mod common;

use common::{check_golden, flip_compare, flip_passes, render};
use tilelight::{builtin, RenderSettings};

#[test]
fn lab_golden() {
    let r = render(&builtin::lab(), RenderSettings::default(), 320, 180);
    check_golden("lab_320x180", &r.png);
}

/// The comparison can fail: a perturbed copy of the render must not pass.
#[test]
fn perturbed_image_fails_the_comparison() {
    let r = render(&builtin::lab(), RenderSettings::default(), 320, 180);
    let (same, _) = flip_compare(&r.png, &r.png);
    assert!(flip_passes(&same) && same.mean == 0.0, "an image must match itself: {same:?}");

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
    let (s, _) = flip_compare(&r.png, &patch);
    println!("darkened patch: {s:?}");
    assert!(!flip_passes(&s), "a darkened patch passed: {s:?}");

    // A colour shift over the whole frame (e.g. a wrong tonemap).
    let mut shifted = r.png.clone();
    for p in shifted.pixels_mut() {
        p[0] = p[0].saturating_add(12);
    }
    let (s, _) = flip_compare(&r.png, &shifted);
    println!("red shift: {s:?}");
    assert!(!flip_passes(&s), "a colour shift passed: {s:?}");
}
