//! Shared helpers of the render tests: GPU-or-skip, reference-image comparison, pixel
//! classification.

#![allow(dead_code)]

use hockle::render::{GpuContext, RenderError, Renderer};
use image::RgbaImage;
use std::path::PathBuf;

/// A renderer on the available adapter, or `None` (with a printed message) when no adapter
/// exists and `HOCKLE_REQUIRE_GPU` is unset. With `HOCKLE_REQUIRE_GPU` set a missing
/// adapter fails the test.
pub fn renderer_or_skip(test: &str) -> Option<Renderer> {
    match GpuContext::new_headless() {
        Ok(gpu) => Some(Renderer::new(gpu)),
        Err(e @ RenderError::NoAdapter(_)) => {
            if std::env::var_os("HOCKLE_REQUIRE_GPU").is_some() {
                panic!("{test}: HOCKLE_REQUIRE_GPU is set but {e}");
            }
            eprintln!("SKIPPED {test}: {e}");
            None
        }
        Err(e) => panic!("{test}: {e}"),
    }
}

/// Folder for test outputs (diff images, inspected frames): `target/test-output/`.
pub fn output_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    std::fs::create_dir_all(&dir).expect("cannot create target/test-output");
    dir
}

/// Tolerance of a reference comparison.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// A pixel "differs" when its largest channel difference exceeds this (0–255).
    pub pixel_threshold: u8,
    /// At most this fraction of pixels may differ.
    pub max_differing_fraction: f64,
    /// The mean absolute channel difference over the image may not exceed this (0–255).
    pub max_mean_abs_diff: f64,
}

/// The tolerance the render reference tests state: rasterizers (lavapipe versions, GPUs)
/// differ at edges and in anti-aliasing, so single pixels may change a lot, but no more than
/// 1 % of the pixels by more than 32 levels and a mean difference under 1.5 levels.
pub const REFERENCE_TOLERANCE: Tolerance = Tolerance {
    pixel_threshold: 32,
    max_differing_fraction: 0.01,
    max_mean_abs_diff: 1.5,
};

/// Compares `img` with `tests/reference/NAME.png`. With `HOCKLE_UPDATE_REFERENCES=1` the
/// reference is (re)written and the test passes; a missing reference is written out and the
/// test fails, asking for review. On a mismatch a diff image goes to
/// `target/test-output/NAME.diff.png` (and the new frame to `NAME.actual.png`).
pub fn compare_with_reference(name: &str, img: &RgbaImage, tol: Tolerance) {
    let reference =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/reference/{name}.png"));
    if std::env::var("HOCKLE_UPDATE_REFERENCES").is_ok_and(|v| v == "1") {
        img.save(&reference)
            .expect("cannot write the reference image");
        eprintln!("updated {}", reference.display());
        return;
    }
    let expected = match image::open(&reference) {
        Ok(e) => e.to_rgba8(),
        Err(_) => {
            img.save(&reference)
                .expect("cannot write the missing reference image");
            panic!(
                "reference {} was missing: written now from this run — review it, commit it, \
                 and rerun (HOCKLE_UPDATE_REFERENCES=1 regenerates all)",
                reference.display()
            );
        }
    };
    assert_eq!(
        expected.dimensions(),
        img.dimensions(),
        "{name}: reference size differs"
    );
    let mut diff = RgbaImage::new(img.width(), img.height());
    let mut differing = 0usize;
    let mut sum = 0f64;
    for ((a, b), d) in img.pixels().zip(expected.pixels()).zip(diff.pixels_mut()) {
        let mut worst = 0u8;
        for c in 0..3 {
            let delta = a[c].abs_diff(b[c]);
            sum += f64::from(delta);
            worst = worst.max(delta);
        }
        if worst > tol.pixel_threshold {
            differing += 1;
        }
        let v = worst.saturating_mul(4);
        *d = image::Rgba([
            v,
            if worst > tol.pixel_threshold { 255 } else { 0 },
            v / 2,
            255,
        ]);
    }
    let n = (img.width() * img.height()) as f64;
    let frac = differing as f64 / n;
    let mean = sum / (3.0 * n);
    if frac > tol.max_differing_fraction || mean > tol.max_mean_abs_diff {
        let out = output_dir();
        let _ = diff.save(out.join(format!("{name}.diff.png")));
        let _ = img.save(out.join(format!("{name}.actual.png")));
        panic!(
            "{name}: differs from tests/reference/{name}.png: {:.3} % pixels differ by > {} \
             (allowed {:.3} %), mean |Δ| {mean:.3} (allowed {}); diff image in {}",
            frac * 100.0,
            tol.pixel_threshold,
            tol.max_differing_fraction * 100.0,
            tol.max_mean_abs_diff,
            out.display()
        );
    }
}

/// What a pixel of a rendered tube shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Paint {
    /// The plain orange tube.
    Tube,
    /// The dark stripe.
    Dark,
    /// The light stripe.
    Light,
    /// Anything else (background, edges).
    Other,
}

/// Classifies a pixel of a plain-coloured tube with stripes.
pub fn classify(p: &image::Rgba<u8>) -> Paint {
    let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
    if r > 110 && r > b + 70 && r > g + 30 {
        Paint::Tube
    } else if (r - b).abs() < 45 && r > 150 && g > 150 {
        Paint::Light
    } else if (r - b).abs() < 45 && r < 90 && g < 90 {
        Paint::Dark
    } else {
        Paint::Other
    }
}

/// True for the clear colour (the renderer's BACKGROUND, sRGB-encoded ≈ (25, 29, 37)).
pub fn is_background(p: &image::Rgba<u8>) -> bool {
    let bg = [25u8, 29, 37];
    (0..3).all(|c| p[c].abs_diff(bg[c]) <= 10)
}

/// Runs of equal classification along a row between columns `x0..x1`, as
/// (paint, first column, length); runs shorter than `min_len` are dropped (edges, AA).
pub fn runs(img: &RgbaImage, y: u32, x0: u32, x1: u32, min_len: u32) -> Vec<(Paint, u32, u32)> {
    let mut out: Vec<(Paint, u32, u32)> = Vec::new();
    for x in x0..x1 {
        let p = classify(img.get_pixel(x, y));
        match out.last_mut() {
            Some(last) if last.0 == p => last.2 += 1,
            _ => out.push((p, x, 1)),
        }
    }
    out.retain(|r| r.2 >= min_len);
    // Merge neighbours that became equal after dropping short runs.
    let mut merged: Vec<(Paint, u32, u32)> = Vec::new();
    for r in out {
        match merged.last_mut() {
            Some(last) if last.0 == r.0 => last.2 = r.1 + r.2 - last.1,
            _ => merged.push(r),
        }
    }
    merged
}
