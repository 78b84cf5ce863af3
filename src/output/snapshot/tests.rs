use super::*;
use crate::dem::dim::Dim;
use crate::dem::step::Stepper;
use crate::dem::world::World;
use crate::output::render::{CATEGORICAL, Canvas, RenderError, Rgb, ink};
use crate::output::testkit::*;

const MM: f64 = 1e-3;

fn bounds(x1: f64, y1: f64) -> Bounds {
    Bounds {
        min: [0.0, 0.0],
        max: [x1, y1],
    }
}

fn opts(colour_by: ColourBy) -> SnapshotOptions {
    SnapshotOptions {
        colour_by,
        ..Default::default()
    }
}

fn draw<D: Dim>(
    w: &World<D>,
    species: &[String],
    o: &SnapshotOptions,
    b: Bounds,
) -> (Canvas, FrameLayout, Scene) {
    let mut s = Scene::default();
    let classes = SizeClasses::new(&w.particles.radius);
    s.extract(w, species, &classes, o, None).unwrap();
    let l = FrameLayout::new(b, o.width).unwrap();
    let cv = render(&s, &l, o, None).unwrap();
    keep(&cv, &format!("{:?}-{}", o.colour_by, s.discs.len()));
    (cv, l, s)
}

/// The settling heap: an 800 px wide image of the 12 mm box with the
/// panel; the view holds hundreds of particle pixels in band colours.
#[test]
fn heap_image_has_expected_size_and_is_not_blank() {
    let (w, sp) = heap();
    let o = opts(ColourBy::Species);
    let b = default_bounds(&w);
    let (cv, l, s) = draw(&w, &sp, &o, b);
    assert_eq!(s.discs.len(), 504);
    assert_eq!(s.walls.len(), 3);
    assert_eq!(cv.width(), 800);
    // Square box: view 620 px wide → 620 px high, + header + margin.
    assert_eq!(
        cv.height(),
        (HEADER_PX + (800.0 - PANEL_PX - 20.0) + 10.0).ceil() as u32
    );
    assert_eq!(l.height, cv.height());
    assert!(distinct_colours(&cv.pixmap) > 20);
    let coloured = cv
        .pixmap
        .pixels()
        .iter()
        .filter(|c| {
            (c.red(), c.green(), c.blue()) == (CATEGORICAL[0].0, CATEGORICAL[0].1, CATEGORICAL[0].2)
        })
        .count();
    assert!(coloured > 5000, "{coloured}");
    // Text in the header (time label, scale bar).
    assert!(ink(&cv.pixmap, Rgb::WHITE, 0, 0, 630, 38) > 200);
}

/// A particle of species 2 at (5 mm, 5 mm): its colour at its centre,
/// white two radii away; species 1 at (2 mm, 8 mm) likewise.
#[test]
fn particle_has_its_colour_at_its_place() {
    let (w, sp) = world2(
        &[
            p2(5.0 * MM, 5.0 * MM, 0.4 * MM, "a"),
            p2(2.0 * MM, 8.0 * MM, 0.3 * MM, "b"),
        ],
        &[],
    );
    let o = opts(ColourBy::Species);
    let (cv, l, s) = draw(&w, &sp, &o, bounds(10.0 * MM, 10.0 * MM));
    assert_eq!(s.categories, vec!["a".to_string(), "b".to_string()]);
    let (x, y) = l.camera.px(5.0 * MM, 5.0 * MM);
    let c = CATEGORICAL[0];
    assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
    let (x2, y2) = l.camera.px(5.0 * MM, 5.8 * MM + 0.1 * MM);
    assert_eq!(rgb(&cv.pixmap, x2, y2), (255, 255, 255));
    let (x, y) = l.camera.px(2.0 * MM, 8.0 * MM);
    let c = CATEGORICAL[1];
    assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
    // Drawn to scale: 0.4 mm radius at 62 px/mm is ~25 px.
    let r_px = l.camera.len(0.4 * MM);
    let (xe, _) = l.camera.px(5.0 * MM, 5.0 * MM);
    let inside = rgb(
        &cv.pixmap,
        xe + r_px - 2.0,
        y - (y - l.camera.px(0.0, 5.0 * MM).1),
    );
    assert_eq!(
        inside,
        (CATEGORICAL[0].0, CATEGORICAL[0].1, CATEGORICAL[0].2)
    );
}

/// Force-network lines: bonds of 1 N and 2 N (and 0.5 N) drawn
/// horizontally; the ink summed across each line (∝ its width)
/// doubles with the force, and the largest has the maximum width.
#[test]
fn force_network_widths_scale_with_force() {
    let mut s = Scene {
        categorical: true,
        ..Default::default()
    };
    // Tiny particles far from the line midpoints set the max width.
    for k in 0..4 {
        s.discs.push(Disc {
            x: 0.5 * MM,
            y: (1.0 + 2.0 * k as f64) * MM,
            depth: 0.0,
            r: 0.25 * MM,
            value: 0.0,
            vx: 0.0,
            vy: 0.0,
        });
    }
    for (y, f) in [(2.0, 1.0), (5.0, 2.0), (8.0, 0.5)] {
        s.bonds.push(Bond {
            a: [1.0 * MM, y * MM],
            b: [9.0 * MM, y * MM],
            force: f,
        });
    }
    let mut o = opts(ColourBy::Species);
    o.force_network = true;
    let l = FrameLayout::new(bounds(10.0 * MM, 10.0 * MM), 800).unwrap();
    let cv = render(&s, &l, &o, None).unwrap();
    let (x, _) = l.camera.px(5.0 * MM, 0.0);
    let darkness = |yc: f64| -> f64 {
        let (_, yp) = l.camera.px(0.0, yc * MM);
        (yp as i32 - 20..yp as i32 + 20)
            .map(|y| 1.0 - rgb(&cv.pixmap, x, y as f32).0 as f64 / 255.0)
            .sum()
    };
    let (d1, d2, d05) = (darkness(2.0), darkness(5.0), darkness(8.0));
    let max_w = bond_max_width(&s, &l.camera) as f64;
    assert!((d2 - max_w).abs() < 0.1 * max_w, "{d2} vs {max_w}");
    assert!((d2 / d1 - 2.0).abs() < 0.1, "{d1} {d2}");
    assert!((d1 / d05 - 2.0).abs() < 0.15, "{d05} {d1}");
    assert_eq!(bond_width(-2.0, 2.0, 6.0), 6.0);
    // Many contacts: one impact does not set the scale.
    let mut many: Vec<Bond> = (0..200)
        .map(|k| Bond {
            a: [0.0; 2],
            b: [1.0; 2],
            force: 1.0 + k as f64 / 199.0,
        })
        .collect();
    many[7].force = 1e6;
    let r = reference_force(&many, &mut vec![]);
    assert!(r > 1.9 && r <= 2.0, "{r}");
}

/// Three discs in a row pressed together: after the contact forces
/// the scene has one bond per active contact carrying the history's
/// elastic normal force, between the centres.
#[test]
fn force_network_comes_from_contact_history() {
    let r = 0.5 * MM;
    let d = 2.0 * r - 1e-3 * r;
    let ps: Vec<P> = (0..3)
        .map(|k| p2(2.0 * MM + k as f64 * d, 2.0 * MM, r, "a"))
        .collect();
    let (mut w, sp) = world2(&ps, &[]);
    // Push them together a little more than the set-up allows.
    for (k, x) in w.particles.pos.iter_mut().enumerate() {
        x.x -= k as f64 * 0.01 * r;
    }
    Stepper::new().compute_forces(&mut w);
    let mut o = opts(ColourBy::Species);
    o.force_network = true;
    let mut s = Scene::default();
    s.extract(&w, &sp, &SizeClasses::new(&w.particles.radius), &o, None)
        .unwrap();
    assert_eq!(s.bonds.len(), 2);
    for (b, h) in s.bonds.iter().zip(
        w.neighbours
            .pair_hist
            .iter()
            .map(|(_, h)| h)
            .filter(|h| h.active),
    ) {
        assert_eq!(b.force, h.normal_force);
        assert!(b.force > 0.0);
        assert!((b.b[0] - b.a[0] - (d - 0.01 * r)).abs() < 1e-12);
    }
}

/// Colour by speed: a colour bar with its title and tick labels in
/// the panel; the fastest particle is yellow, the slowest dark.
#[test]
fn colour_scale_is_labelled() {
    let mut a = p2(3.0 * MM, 5.0 * MM, 0.4 * MM, "a");
    a.v = [0.0, 0.0, 0.0];
    let mut b = p2(7.0 * MM, 5.0 * MM, 0.4 * MM, "a");
    b.v = [0.2, 0.0, 0.0];
    let (w, sp) = world2(&[a, b], &[]);
    let o = opts(ColourBy::Speed);
    let (cv, l, _) = draw(&w, &sp, &o, bounds(10.0 * MM, 10.0 * MM));
    let [px, py, pw, _] = l.panel;
    // Labels right of the 16 px bar, and the title above it.
    let labels = ink(
        &cv.pixmap,
        Rgb::WHITE,
        (px + 20.0) as u32,
        (py + 20.0) as u32,
        (px + pw) as u32,
        (py + 300.0) as u32,
    );
    assert!(labels > 150, "{labels}");
    let title = ink(
        &cv.pixmap,
        Rgb::WHITE,
        px as u32,
        py as u32,
        (px + pw) as u32,
        (py + 14.0) as u32,
    );
    assert!(title > 40, "{title}");
    let (x, y) = l.camera.px(7.0 * MM, 5.0 * MM);
    let fast = rgb(&cv.pixmap, x, y);
    assert!(fast.0 > 200 && fast.1 > 200 && fast.2 < 90, "{fast:?}");
    let (x, y) = l.camera.px(3.0 * MM, 5.0 * MM);
    let slow = rgb(&cv.pixmap, x, y);
    assert!(slow.0 < 100 && slow.1 < 40, "{slow:?}");
}

/// Walls are drawn where they are at the frame's time: a segment
/// moving at 1 m/s from y = 2 mm is at 5 mm at t = 3 ms; a removed
/// shutter is not drawn.
#[test]
fn walls_at_their_current_positions() {
    let walls = vec![
        segment(
            [1.0 * MM, 2.0 * MM],
            [9.0 * MM, 2.0 * MM],
            "velocity = [0.0, 1.0, 0.0]\n",
        ),
        segment(
            [1.0 * MM, 8.0 * MM],
            [9.0 * MM, 8.0 * MM],
            "remove_at = 1.0e-3\n",
        ),
    ];
    let (mut w, sp) = world2(&[p2(5.0 * MM, 0.5 * MM, 0.2 * MM, "a")], &walls);
    let o = opts(ColourBy::Species);
    let b = bounds(10.0 * MM, 10.0 * MM);
    let dark = |cv: &Canvas, l: &FrameLayout, y: f64| {
        let (x, yp) = l.camera.px(5.0 * MM, y * MM);
        rgb(&cv.pixmap, x, yp).0 < 100
    };
    let (cv, l, _) = draw(&w, &sp, &o, b);
    assert!(dark(&cv, &l, 2.0) && dark(&cv, &l, 8.0) && !dark(&cv, &l, 5.0));
    w.time = 3e-3;
    let (cv, l, s) = draw(&w, &sp, &o, b);
    assert_eq!(s.walls.len(), 1);
    assert!(dark(&cv, &l, 5.0) && !dark(&cv, &l, 2.0) && !dark(&cv, &l, 8.0));
}

/// 3-D front view: of two overlapping spheres the one at larger z is
/// in front; front and back walls are left out. A slice through z
/// of the far one shows only it, at its cross-section radius.
#[test]
fn three_d_front_view_and_slice() {
    let mut near = p2(5.0 * MM, 5.0 * MM, 0.5 * MM, "near");
    near.x[2] = 2.0 * MM;
    let mut far = p2(5.3 * MM, 5.0 * MM, 0.5 * MM, "far");
    far.x[2] = 0.5 * MM;
    let back = "kind = \"rectangle\"\ncorner = [0.0, 0.0, 0.0]\nedge_a = [0.01, 0.0, 0.0]\nedge_b = [0.0, 0.01, 0.0]\nmaterial = \"steel\"\n".to_string();
    let side = "kind = \"rectangle\"\ncorner = [0.001, 0.0, 0.0]\nedge_a = [0.0, 0.01, 0.0]\nedge_b = [0.0, 0.0, 0.003]\nmaterial = \"steel\"\n".to_string();
    let (w, sp) = world3(&[far, near], &[back, side]);
    let o = opts(ColourBy::Species);
    let b = bounds(10.0 * MM, 10.0 * MM);
    let (cv, l, s) = draw(&w, &sp, &o, b);
    assert_eq!(s.walls.len(), 1, "the back wall is left out");
    assert_eq!(s.caption, "front view");
    let (x, y) = l.camera.px(5.15 * MM, 5.0 * MM);
    let idx = sp.iter().position(|n| n == "near").unwrap();
    let c = CATEGORICAL[idx];
    assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
    // Slice at z = 0.8 mm: cuts "far" (r' = 0.4 mm) only.
    let mut o = o;
    o.view = View::Slice { z: 0.8 * MM };
    let (cv, l, s) = draw(&w, &sp, &o, b);
    assert_eq!(s.discs.len(), 1);
    assert!((s.discs[0].r - 0.4 * MM).abs() < 1e-12);
    let fi = sp.iter().position(|n| n == "far").unwrap();
    let c = CATEGORICAL[fi];
    let (x, y) = l.camera.px(5.3 * MM, 5.0 * MM);
    assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
    let (x, y) = l.camera.px(4.7 * MM, 5.0 * MM);
    assert_eq!(rgb(&cv.pixmap, x, y), (255, 255, 255));
}

/// A 3-D bed of three z layers (one species each, offset in x): the
/// front view shows the front layer's colour where layers overlap
/// and the back layers' where they peek out.
#[test]
fn three_d_layers_front_view() {
    let mut ps = vec![];
    for (k, sp) in ["back", "middle", "front"].into_iter().enumerate() {
        for i in 0..12 {
            for j in 0..8 {
                let mut q = p2(
                    (1.0 + i as f64 * 0.8 + k as f64 * 0.25) * MM,
                    (1.0 + j as f64 * 0.8) * MM,
                    0.38 * MM,
                    sp,
                );
                q.x[2] = (0.5 + k as f64 * 0.8) * MM;
                ps.push(q);
            }
        }
    }
    let box_walls: Vec<String> = [
        (
            "[0.0, 0.0, 0.0]",
            "[0.0115, 0.0, 0.0]",
            "[0.0, 0.0, 0.0025]",
        ),
        ("[0.0, 0.0, 0.0]", "[0.0, 0.008, 0.0]", "[0.0, 0.0, 0.0025]"),
        (
            "[0.0115, 0.0, 0.0]",
            "[0.0, 0.008, 0.0]",
            "[0.0, 0.0, 0.0025]",
        ),
        ("[0.0, 0.0, 0.0]", "[0.0115, 0.0, 0.0]", "[0.0, 0.008, 0.0]"),
    ]
    .iter()
    .map(|(c, a, b)| {
        format!(
            "kind = \"rectangle\"\ncorner = {c}\nedge_a = {a}\nedge_b = {b}\nmaterial = \"steel\"\n"
        )
    })
    .collect();
    let (w, sp) = world3(&ps, &box_walls);
    let o = opts(ColourBy::Species);
    let (cv, l, s) = draw(&w, &sp, &o, default_bounds(&w));
    assert_eq!(s.discs.len(), 288);
    assert_eq!(
        s.walls.len(),
        3,
        "the back wall (normal along z) is left out"
    );
    assert!(s.discs.windows(2).all(|d| d[0].depth <= d[1].depth));
    let colour = |name: &str| {
        let c = CATEGORICAL[sp.iter().position(|n| n == name).unwrap()];
        (c.0, c.1, c.2)
    };
    // The centre of a front sphere.
    let (x, y) = l.camera.px((1.5 + 0.8 * 3.0) * MM, (1.0 + 0.8 * 3.0) * MM);
    assert_eq!(rgb(&cv.pixmap, x, y), colour("front"));
    // Left of the first front column only the back layer is there.
    let (x, y) = l.camera.px(0.7 * MM, 1.0 * MM);
    assert_eq!(rgb(&cv.pixmap, x, y), colour("back"));
}

#[test]
fn size_classes_and_scalars() {
    let c = SizeClasses::new(&[1e-4, 2e-4, 1e-4, 2e-4 + 1e-18]);
    assert_eq!(c.len(), 2);
    assert_eq!(c.class_of(2e-4), 1);
    assert_eq!(c.label(0), "d = 200 µm");
    let many: Vec<f64> = (0..100).map(|k| 1e-4 + k as f64 * 1e-6).collect();
    let c = SizeClasses::new(&many);
    assert_eq!(c.len(), 8);
    assert_eq!(c.class_of(1e-4), 0);
    assert_eq!(c.class_of(1.99e-4), 7);
    // A scalar with the wrong length is an error, not a blank picture.
    let (w, sp) = world2(&[p2(5.0 * MM, 5.0 * MM, 0.4 * MM, "a")], &[]);
    let mut s = Scene::default();
    let o = opts(ColourBy::Scalar);
    let bad = ParticleScalar {
        label: "x",
        values: &[1.0, 2.0],
    };
    assert!(s.extract(&w, &sp, &c, &o, Some(&bad)).is_err());
    assert!(s.extract(&w, &sp, &c, &o, None).is_err());
    // An empty view is an error too.
    let empty = Scene::default();
    let l = FrameLayout::new(bounds(1.0, 1.0), 400).unwrap();
    assert!(matches!(
        render(&empty, &l, &o, None),
        Err(RenderError::Empty(_))
    ));
    assert!(FrameLayout::new(Bounds::EMPTY, 400).is_err());
}
