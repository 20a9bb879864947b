//! Headless render tests on whatever adapter exists (lavapipe in CI): placement, stripe
//! winding measured from pixels, buckled vs straight, odd sizes (row padding), colour-by
//! modes and reference images (tests/reference/README.md: tolerance; regenerate with
//! `HOCKLE_UPDATE_REFERENCES=1 cargo test --profile test --test it render::`).

use crate::render_support;

use crate::render_support::{
    Paint, REFERENCE_TOLERANCE, compare_with_reference, renderer_or_skip, runs,
};
use glam::Vec3;
use hockle::render::headless::{ViewSettings, snapshot_image};
use hockle::render::mesh::MeshOptions;
use hockle::render::{ColorBy, OrbitCamera, synthetic};

/// Side view of the unit rod along +x: camera on −y, level, looking at the rod's middle.
fn side_camera() -> OrbitCamera {
    OrbitCamera {
        target: Vec3::new(0.5, 0.0, 0.0),
        distance_m: 1.6,
        yaw_rad: -std::f32::consts::FRAC_PI_2,
        pitch_rad: 0.0,
        fov_y_rad: 40f32.to_radians(),
    }
}

fn side_view() -> ViewSettings {
    ViewSettings {
        camera: Some(side_camera()),
        mesh: MeshOptions {
            clamps: false,
            grid: false,
            ..MeshOptions::default()
        },
        legend: false,
        stripes: true,
    }
}

/// Stripe runs along the tube's visible centre line (the image row through the axis).
fn centre_line_runs(
    img: &image::RgbaImage,
    cam: &OrbitCamera,
) -> (Vec<(Paint, u32, u32)>, f32, f32) {
    let size = img.dimensions();
    let (x0, y0) = cam
        .project(Vec3::new(0.0, 0.0, 0.0), size)
        .expect("start in view");
    let (x1, y1) = cam
        .project(Vec3::new(1.0, 0.0, 0.0), size)
        .expect("end in view");
    assert!((y0 - y1).abs() < 1.0, "the axis is level in this view");
    let y = y0.round() as u32;
    (runs(img, y, x0.ceil() as u32, x1.floor() as u32, 3), x0, x1)
}

#[test]
fn straight_rod_with_one_turn_shows_one_turn_of_stripes_where_the_camera_puts_it() {
    let Some(mut renderer) = renderer_or_skip("straight_rod_one_turn") else {
        return;
    };
    let size = (640, 360);
    let snap = synthetic::straight(1.0, 100, 1.0);
    let view = side_view();
    let img = snapshot_image(&mut renderer, &snap, size, &view).expect("render");
    let _ = img.save(render_support::output_dir().join("straight_r1.png"));
    let cam = side_camera();

    // Placement: the tube occupies the projected axis row between the projected ends, and
    // the background lies beyond them and above/below the tube's projected radius.
    let (x0, y) = cam.project(Vec3::ZERO, size).expect("in view");
    let (x1, _) = cam.project(Vec3::X, size).expect("in view");
    let radius = hockle::render::mesh::tube_radius_m(&snap, &view.mesh);
    let (_, y_top) = cam
        .project(Vec3::new(0.5, -radius, radius), size)
        .expect("in view");
    let row = y.round() as u32;
    let tube_px = (x0.ceil() as u32 + 2..x1.floor() as u32 - 2)
        .filter(|&x| !render_support::is_background(img.get_pixel(x, row)))
        .count() as f32;
    assert!(
        tube_px > 0.97 * (x1 - x0 - 4.0),
        "tube covers the projected axis: {tube_px} of {} px",
        x1 - x0
    );
    for x in [x0 - 6.0, x1 + 6.0] {
        let p = img.get_pixel(x as u32, row);
        assert!(
            render_support::is_background(p),
            "background beyond the end at x={x}: {p:?}"
        );
    }
    let half_px = y - y_top;
    assert!(half_px > 3.0, "tube is visibly thick ({half_px} px)");
    let above = img.get_pixel(((x0 + x1) / 2.0) as u32, (y - half_px - 4.0) as u32);
    assert!(
        render_support::is_background(above),
        "background above the tube: {above:?}"
    );

    // Winding: one dark stripe crossing at mid-length, light stripe at both ends.
    let (r, x0, x1) = centre_line_runs(&img, &cam);
    let dark: Vec<_> = r.iter().filter(|r| r.0 == Paint::Dark).collect();
    assert_eq!(
        dark.len(),
        1,
        "one turn: one dark stripe crossing, runs {r:?}"
    );
    let mid = dark[0].1 as f32 + dark[0].2 as f32 / 2.0;
    let s = (mid - x0) / (x1 - x0);
    assert!(
        (s - 0.5).abs() < 0.03,
        "dark stripe at s = {s}, expected 0.5"
    );
}

#[test]
fn stripe_crossings_count_the_turns_of_twist() {
    let Some(mut renderer) = renderer_or_skip("stripe_turns") else {
        return;
    };
    let cam = side_camera();
    for turns in [0.0, 2.0, 3.0, 5.0] {
        let snap = synthetic::straight(1.0, 200, turns);
        let img = snapshot_image(&mut renderer, &snap, (1280, 400), &side_view()).expect("render");
        let (r, x0, x1) = centre_line_runs(&img, &cam);
        let dark: Vec<f32> = r
            .iter()
            .filter(|r| r.0 == Paint::Dark)
            .map(|r| ((r.1 as f32 + r.2 as f32 / 2.0) - x0) / (x1 - x0))
            .collect();
        assert_eq!(
            dark.len(),
            turns as usize,
            "R = {turns}: dark crossings {dark:?}, runs {r:?}"
        );
        // Crossings at s = (k + ½)/R: the stripe winds uniformly.
        for (k, s) in dark.iter().enumerate() {
            let expected = (k as f32 + 0.5) / turns as f32;
            assert!(
                (s - expected).abs() < 0.02,
                "R = {turns}: crossing {k} at {s}, expected {expected}"
            );
        }
    }
}

#[test]
fn buckled_rod_differs_from_straight() {
    let Some(mut renderer) = renderer_or_skip("buckled_differs") else {
        return;
    };
    let view = ViewSettings {
        camera: Some(side_camera()),
        ..ViewSettings::default()
    };
    let straight = snapshot_image(
        &mut renderer,
        &synthetic::straight(1.0, 100, 0.0),
        (400, 300),
        &view,
    )
    .expect("render");
    let buckled = snapshot_image(
        &mut renderer,
        &synthetic::buckled(1.0, 100, 0.1, 0.12, 0.0),
        (400, 300),
        &view,
    )
    .expect("render");
    let differing = straight
        .pixels()
        .zip(buckled.pixels())
        .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 40))
        .count();
    assert!(differing > 2000, "only {differing} pixels differ");
}

#[test]
fn odd_size_reads_back_with_padded_rows() {
    let Some(mut renderer) = renderer_or_skip("odd_size") else {
        return;
    };
    let snap = synthetic::straight(1.0, 100, 1.0);
    let img = snapshot_image(&mut renderer, &snap, (333, 217), &side_view()).expect("render");
    assert_eq!(img.dimensions(), (333, 217));
    // A mis-strided readback shears the image: the level rod would be slanted. Check that
    // the tube's rows are the same at the left and right ends of the rod.
    let cam = side_camera();
    let size = img.dimensions();
    let (x0, _) = cam
        .project(Vec3::new(0.1, 0.0, 0.0), size)
        .expect("in view");
    let (x1, _) = cam
        .project(Vec3::new(0.9, 0.0, 0.0), size)
        .expect("in view");
    let rows = |x: f32| {
        (0..size.1)
            .filter(|&y| !render_support::is_background(img.get_pixel(x as u32, y)))
            .collect::<Vec<_>>()
    };
    let (a, b) = (rows(x0), rows(x1));
    assert!(!a.is_empty(), "tube visible at the left");
    // A wrong stride would shift every row by (1536 − 1332)/4 = 51 pixels; allow ±1 px of
    // anti-aliasing at the silhouette.
    let near = |p: Option<&u32>, q: Option<&u32>| matches!((p, q), (Some(p), Some(q)) if p.abs_diff(*q) <= 1);
    assert!(
        near(a.first(), b.first()),
        "top rows left/right {:?} {:?}",
        a.first(),
        b.first()
    );
    assert!(
        near(a.last(), b.last()),
        "bottom rows left/right {:?} {:?}",
        a.last(),
        b.last()
    );
    let (_, y_axis) = cam
        .project(Vec3::new(0.5, 0.0, 0.0), size)
        .expect("in view");
    let mid = (a[0] + a[a.len() - 1]) as f32 / 2.0;
    assert!(
        (mid - y_axis).abs() < 1.5,
        "tube centred on the projected axis: {mid} vs {y_axis}"
    );
    compare_with_reference("straight_r1_333x217", &img, REFERENCE_TOLERANCE);
}

#[test]
fn reference_images_match() {
    let Some(mut renderer) = renderer_or_skip("reference_images") else {
        return;
    };
    let default_view = ViewSettings::default();
    let cases = [
        (
            "buckled_plain",
            synthetic::buckled(1.0, 100, 0.2, 0.2, 1.0),
            ColorBy::Plain,
        ),
        (
            "buckled_bending",
            synthetic::buckled(1.0, 100, 0.2, 0.2, 0.0),
            ColorBy::Bending,
        ),
        (
            "helix_twist",
            synthetic::helix(200, 3.0, 0.08, 0.25, 2.0),
            ColorBy::Twist,
        ),
    ];
    for (name, snap, color_by) in cases {
        let view = ViewSettings {
            mesh: MeshOptions {
                color_by,
                ..default_view.mesh
            },
            ..default_view
        };
        let img = snapshot_image(&mut renderer, &snap, (480, 320), &view).expect("render");
        compare_with_reference(name, &img, REFERENCE_TOLERANCE);
    }
}

#[test]
fn every_color_mode_renders_a_legend() {
    let Some(mut renderer) = renderer_or_skip("color_modes") else {
        return;
    };
    let snap = synthetic::helix(120, 2.0, 0.1, 0.3, 1.0);
    for mode in ColorBy::ALL {
        let view = ViewSettings {
            mesh: MeshOptions {
                color_by: mode,
                ..MeshOptions::default()
            },
            ..ViewSettings::default()
        };
        let img = snapshot_image(&mut renderer, &snap, (400, 300), &view).expect("render");
        // The colour bar sits at the right edge (not for plain).
        let x = 400 - 400 / 40 - 4;
        let (top, bottom) = (
            img.get_pixel(x, 300 / 8 + 2),
            img.get_pixel(x, 300 - 300 / 8 - 2),
        );
        let bar = top != bottom;
        assert_eq!(
            bar,
            mode != ColorBy::Plain,
            "{mode:?}: colour bar {top:?} {bottom:?}"
        );
    }
}

#[test]
fn the_twisting_clamp_visibly_turns() {
    let Some(mut renderer) = renderer_or_skip("clamp_turns") else {
        return;
    };
    let view = ViewSettings {
        mesh: MeshOptions {
            clamps: true,
            grid: false,
            ..MeshOptions::default()
        },
        ..side_view()
    };
    // The clamp's a1 face is marked blue; seen from −y it faces away at R = 0 (a1 = +y at
    // the end) and toward the camera after half a turn (a1 = −y). The jaw is 1.4 r thick
    // along the rod, so its marked face shows ~140 px here.
    let blue = |turns: f64, renderer: &mut hockle::render::Renderer| {
        let snap = synthetic::straight(1.0, 100, turns);
        let img = snapshot_image(renderer, &snap, (640, 360), &view).expect("render");
        img.pixels()
            .filter(|p| p[2] > 150 && i32::from(p[2]) > i32::from(p[0]) + 80 && p[1] > 80)
            .count()
    };
    let (b0, b_half) = (blue(0.0, &mut renderer), blue(0.5, &mut renderer));
    assert!(b0 < 20, "marked face hidden at R = 0 ({b0} px)");
    assert!(
        b_half > 80,
        "marked face turned toward the camera at R = 1/2 ({b_half} px)"
    );
}
