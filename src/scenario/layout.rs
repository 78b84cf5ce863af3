//! Die-filling geometry, generalised from the reference deck of
//! docs/spec/scenarios.md §C (x horizontal, y up, z thickness; metres):
//!
//! ```text
//!   lid ───────────────────────────────────────────────  y_lid = y_top + H + 1 mm
//!   │                     ┌── shoe top ──┐             │
//!   cover            shoe │              │ shoe        cover
//!   │  left platform      │ (moving: right of die)    │
//!   └──────────────┐      └──────────────┘ ┌──────────┘  y_top = y_floor + depth
//!                  │ die                   │
//!                  └──── floor / punch ────┘              y_floor = 2 mm
//!   x_c1 = 1 mm    x_L = x_c1 + W_s + 5 mm   x_R = x_L + b0   x_c2 = x_R + 2 mm + W_s + 1 mm
//! ```
//!
//! A moving shoe starts 2 mm to the right of the die; a stationary shoe is
//! centred over it. With die 7 × 7 mm, shoe 14 × 12 mm this reproduces the
//! deck exactly: die walls at x = 0.020 and 0.027 from y = 0.002 to 0.009,
//! platforms at y = 0.009 from 0.001 to 0.020 and 0.027 to 0.044, covers at
//! x = 0.001 and 0.044 up to the lid at y = 0.022, shoe walls at x = 0.029
//! and 0.043 up to the shoe top at y = 0.021. Walls are numbered as in the
//! deck (1 die left, 2 die right, 3 die floor/punch, 4–5 platforms, 6–7
//! covers, 8 lid, 9–11 shoe), followed by the shutter and the temporary
//! bi-column wall when present.
//!
//! One departure from the deck, for a moving shoe only: its side walls end
//! `shoe_clearance` above the platform (by default the largest particle
//! radius, kept below the smallest diameter so that no particle passes
//! under). With no gap the moving wall's lower end reaches the die's far
//! corner with zero clearance; a particle caught there is crushed to an
//! overlap of up to its radius and erupts from the die, taking a quarter of
//! the die's contents with it in the small moving-shoe example. The deck's
//! exact geometry is `shoe.clearance = 0`.

/// Clearances of the frame (metres), as in the reference deck.
pub const MARGIN: f64 = 1.0e-3;
pub const FLOOR: f64 = 2.0e-3;
pub const SHOE_GAP: f64 = 2.0e-3;
pub const LEFT_RUN_EXTRA: f64 = 5.0e-3;

/// A wall of the frame as a 2-D segment (extruded through the slab in 3-D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameWall {
    pub name: &'static str,
    pub a: [f64; 2],
    pub b: [f64; 2],
    /// Velocity while moving.
    pub velocity: [f64; 2],
    pub start_time: f64,
    pub stop_time: f64,
    pub remove_at: f64,
}

impl FrameWall {
    fn fixed(name: &'static str, a: [f64; 2], b: [f64; 2]) -> Self {
        FrameWall {
            name,
            a,
            b,
            velocity: [0.0, 0.0],
            start_time: 0.0,
            stop_time: 1e30,
            remove_at: 1e30,
        }
    }
}

/// The numbers of a die-filling geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub die_left: f64,
    pub die_right: f64,
    pub die_floor: f64,
    pub die_top: f64,
    pub cover_left: f64,
    pub cover_right: f64,
    pub lid: f64,
    pub shoe_left: f64,
    pub shoe_right: f64,
    pub shoe_top: f64,
    /// Gap between the shoe's side walls and the platform (0 in the deck).
    pub shoe_clearance: f64,
}

impl Layout {
    /// `moving`: the shoe starts beside the die instead of over it.
    pub fn new(
        die_width: f64,
        die_depth: f64,
        shoe_width: f64,
        shoe_height: f64,
        moving: bool,
    ) -> Self {
        let cover_left = MARGIN;
        let die_left = cover_left + shoe_width + LEFT_RUN_EXTRA;
        let die_right = die_left + die_width;
        let die_floor = FLOOR;
        let die_top = die_floor + die_depth;
        let cover_right = die_right + SHOE_GAP + shoe_width + MARGIN;
        let shoe_left = if moving {
            die_right + SHOE_GAP
        } else {
            die_left - 0.5 * (shoe_width - die_width)
        };
        Layout {
            die_left,
            die_right,
            die_floor,
            die_top,
            cover_left,
            cover_right,
            lid: die_top + shoe_height + MARGIN,
            shoe_left,
            shoe_right: shoe_left + shoe_width,
            shoe_top: die_top + shoe_height,
            shoe_clearance: 0.0,
        }
    }

    /// Time a shoe moving at `v` needs until its trailing wall has passed
    /// the die's leading edge (the die is then closed off from the shoe).
    pub fn shoe_pass_time(&self, v: f64) -> f64 {
        (self.shoe_right - self.die_left) / v
    }

    /// Shoe travel before it stops: past the die by one margin, but never
    /// into the left cover.
    pub fn shoe_travel(&self) -> f64 {
        (self.shoe_right - self.die_left + MARGIN)
            .min(self.shoe_left - self.cover_left - 0.5 * MARGIN)
    }

    /// Time a moving shoe needs to cover the die opening completely.
    pub fn shoe_cover_time(&self, v: f64) -> f64 {
        ((self.shoe_left - self.die_left) / v).max(0.0)
    }

    /// The frame walls in deck order. `shoe_velocity` > 0 moves the shoe to
    /// the left from t = 0; `punch` = Some((v_p, start)) turns the die floor
    /// into a punch at the opening moving down from `start` until it reaches
    /// the floor depth; `shutter` adds a shutter across the die opening and
    /// `divider` a temporary vertical wall at the shoe centre, both removed
    /// at t = 0.
    pub fn walls(
        &self,
        shoe_velocity: f64,
        punch: Option<(f64, f64)>,
        shutter: bool,
        divider: bool,
    ) -> Vec<FrameWall> {
        let l = self;
        let mut w = vec![
            FrameWall::fixed(
                "die left",
                [l.die_left, l.die_floor],
                [l.die_left, l.die_top],
            ),
            FrameWall::fixed(
                "die right",
                [l.die_right, l.die_floor],
                [l.die_right, l.die_top],
            ),
            match punch {
                None => FrameWall::fixed(
                    "die floor",
                    [l.die_left, l.die_floor],
                    [l.die_right, l.die_floor],
                ),
                Some((vp, start)) => FrameWall {
                    velocity: [0.0, -vp],
                    start_time: start,
                    stop_time: start + (l.die_top - l.die_floor) / vp,
                    ..FrameWall::fixed("punch", [l.die_left, l.die_top], [l.die_right, l.die_top])
                },
            },
            FrameWall::fixed(
                "left platform",
                [l.cover_left, l.die_top],
                [l.die_left, l.die_top],
            ),
            FrameWall::fixed(
                "right platform",
                [l.die_right, l.die_top],
                [l.cover_right, l.die_top],
            ),
            FrameWall::fixed(
                "left cover",
                [l.cover_left, l.die_top],
                [l.cover_left, l.lid],
            ),
            FrameWall::fixed(
                "right cover",
                [l.cover_right, l.die_top],
                [l.cover_right, l.lid],
            ),
            FrameWall::fixed("lid", [l.cover_left, l.lid], [l.cover_right, l.lid]),
            FrameWall::fixed(
                "shoe left",
                [l.shoe_left, l.die_top + l.shoe_clearance],
                [l.shoe_left, l.shoe_top],
            ),
            FrameWall::fixed(
                "shoe right",
                [l.shoe_right, l.die_top + l.shoe_clearance],
                [l.shoe_right, l.shoe_top],
            ),
            FrameWall::fixed(
                "shoe top",
                [l.shoe_left, l.shoe_top],
                [l.shoe_right, l.shoe_top],
            ),
        ];
        if shoe_velocity > 0.0 {
            let stop = self.shoe_travel() / shoe_velocity;
            for s in &mut w[8..11] {
                s.velocity = [-shoe_velocity, 0.0];
                s.stop_time = stop;
            }
        }
        if shutter {
            w.push(FrameWall {
                remove_at: 0.0,
                ..FrameWall::fixed("shutter", [l.die_left, l.die_top], [l.die_right, l.die_top])
            });
        }
        if divider {
            let x = 0.5 * (l.shoe_left + l.shoe_right);
            w.push(FrameWall {
                remove_at: 0.0,
                ..FrameWall::fixed("divider", [x, l.die_top], [x, l.shoe_top])
            });
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    /// The builder reproduces the reference deck geometry of docs/spec/scenarios.md §C
    /// exactly (to 1e-12 m, i.e. floating-point rounding of the sums).
    #[test]
    fn reproduces_reference_deck() {
        let l = Layout::new(0.007, 0.007, 0.014, 0.012, true);
        let w = l.walls(0.0, None, false, false);
        let deck: [([f64; 2], [f64; 2]); 11] = [
            ([0.0200, 0.0020], [0.0200, 0.0090]),
            ([0.0270, 0.0020], [0.0270, 0.0090]),
            ([0.0200, 0.0020], [0.0270, 0.0020]),
            ([0.0010, 0.0090], [0.0200, 0.0090]),
            ([0.0270, 0.0090], [0.0440, 0.0090]),
            ([0.0010, 0.0090], [0.0010, 0.0220]),
            ([0.0440, 0.0090], [0.0440, 0.0220]),
            ([0.0010, 0.0220], [0.0440, 0.0220]),
            ([0.0290, 0.0090], [0.0290, 0.0210]),
            ([0.0430, 0.0090], [0.0430, 0.0210]),
            ([0.0290, 0.0210], [0.0430, 0.0210]),
        ];
        assert_eq!(w.len(), 11);
        for (k, (a, b)) in deck.iter().enumerate() {
            assert!(
                close(w[k].a, *a) && close(w[k].b, *b),
                "wall {}: {:?}",
                k + 1,
                w[k]
            );
        }
    }

    #[test]
    fn stationary_shoe_is_centred_and_moving_shoe_passes_the_die() {
        let l = Layout::new(0.002, 0.002, 0.004, 0.006, false);
        assert!(
            (0.5 * (l.shoe_left + l.shoe_right) - 0.5 * (l.die_left + l.die_right)).abs() < 1e-15
        );
        let m = Layout::new(0.004, 0.008, 0.010, 0.008, true);
        let w = m.walls(0.1, None, false, false);
        let travel = w[8].velocity[0].abs() * w[8].stop_time;
        assert!(m.shoe_right - travel < m.die_left);
        assert!(m.shoe_left - travel > m.cover_left);
    }
}
