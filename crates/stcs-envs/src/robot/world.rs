//! The arena's geometry: walls, the central box, the light, and the
//! disc-overlap and ray-casting queries the simulator needs.

use serde::{Deserialize, Serialize};

/// Half the side of the square arena, m (the arena is `[-1, 1]²`).
pub const ARENA_HALF: f64 = 1.0;
/// Position of the point light `(x, y, z)`, m: above the `(1, 1)` corner, 1 m up.
pub const LIGHT_POSITION: [f64; 3] = [1.0, 1.0, 1.0];

/// An axis-aligned rectangle on the floor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Smallest x.
    pub x_min: f64,
    /// Smallest y.
    pub y_min: f64,
    /// Largest x.
    pub x_max: f64,
    /// Largest y.
    pub y_max: f64,
}

impl Rect {
    /// The square `[-half, half]²`.
    pub fn centred_square(half: f64) -> Self {
        Self {
            x_min: -half,
            y_min: -half,
            x_max: half,
            y_max: half,
        }
    }

    /// Whether `(x, y)` lies inside or on the rectangle.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x_min && x <= self.x_max && y >= self.y_min && y <= self.y_max
    }

    /// The rectangle's point closest to `(x, y)`.
    #[inline]
    pub fn closest_point(&self, x: f64, y: f64) -> (f64, f64) {
        (
            x.clamp(self.x_min, self.x_max),
            y.clamp(self.y_min, self.y_max),
        )
    }

    /// Distance `t >= 0` along the ray `o + t·d` (`d` need not be unit; `t` is
    /// then in units of `|d|`) to the first point of the rectangle, or
    /// `f64::INFINITY` if the ray misses it. `0` if `o` is inside.
    #[inline]
    pub fn ray_hit(&self, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for (o, d, lo, hi) in [
            (ox, dx, self.x_min, self.x_max),
            (oy, dy, self.y_min, self.y_max),
        ] {
            if d == 0.0 {
                if o < lo || o > hi {
                    return f64::INFINITY;
                }
            } else {
                let (a, b) = ((lo - o) / d, (hi - o) / d);
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                t0 = t0.max(a);
                t1 = t1.min(b);
                if t0 > t1 {
                    return f64::INFINITY;
                }
            }
        }
        t0
    }
}

/// A point where the robot's disc would overlap an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The obstacle's point closest to the disc centre, x.
    pub x: f64,
    /// The obstacle's point closest to the disc centre, y.
    pub y: f64,
    /// How far the disc reaches into the obstacle, m (> 0).
    pub depth: f64,
}

/// The static arena: walls on the border of `[-1, 1]²` and one central box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct World {
    obstacle: Rect,
}

/// Distance along a unit direction `(dx, dy)` from `(ox, oy)` to the first
/// of the lines `x = ±a`, `y = ±a` ahead, capped at `max`: the walls, for a
/// point (`a = ARENA_HALF`) or a disc of radius `r` (`a = ARENA_HALF - r`).
#[inline]
fn walls_distance(a: f64, ox: f64, oy: f64, dx: f64, dy: f64, max: f64) -> f64 {
    let mut t = max;
    if dx > 0.0 {
        t = t.min((a - ox) / dx);
    } else if dx < 0.0 {
        t = t.min((-a - ox) / dx);
    }
    if dy > 0.0 {
        t = t.min((a - oy) / dy);
    } else if dy < 0.0 {
        t = t.min((-a - oy) / dy);
    }
    t
}

impl World {
    /// An arena with the central box `[-box_half, box_half]²`.
    pub fn new(box_half: f64) -> Self {
        Self {
            obstacle: Rect::centred_square(box_half),
        }
    }

    /// The arena (inner faces of the walls).
    pub fn arena(&self) -> Rect {
        Rect::centred_square(ARENA_HALF)
    }

    /// The central box.
    pub fn obstacle(&self) -> Rect {
        self.obstacle
    }

    /// The deepest overlap of a disc of radius `r` at `(x, y)` with a wall or
    /// the box, or `None` if it is clear (touching counts as clear).
    pub fn overlap(&self, x: f64, y: f64, r: f64) -> Option<Contact> {
        let mut best: Option<Contact> = None;
        let mut consider = |c: Contact| {
            if c.depth > 0.0 && best.is_none_or(|b| c.depth > b.depth) {
                best = Some(c);
            }
        };
        let a = ARENA_HALF;
        consider(Contact {
            x: -a,
            y,
            depth: r - (x + a),
        });
        consider(Contact {
            x: a,
            y,
            depth: r - (a - x),
        });
        consider(Contact {
            x,
            y: -a,
            depth: r - (y + a),
        });
        consider(Contact {
            x,
            y: a,
            depth: r - (a - y),
        });
        let (qx, qy) = self.obstacle.closest_point(x, y);
        let d = (x - qx).hypot(y - qy);
        consider(Contact {
            x: qx,
            y: qy,
            depth: r - d,
        });
        best
    }

    /// Distance along a unit direction `(dx, dy)` from `(ox, oy)` to the first
    /// wall or box face, capped at `max`.
    pub fn ray(&self, ox: f64, oy: f64, dx: f64, dy: f64, max: f64) -> f64 {
        let t = walls_distance(ARENA_HALF, ox, oy, dx, dy, max);
        t.min(self.obstacle.ray_hit(ox, oy, dx, dy)).max(0.0)
    }

    /// How far a disc of radius `r` centred at `(ox, oy)` can move along the
    /// unit direction `(dx, dy)` before it touches a wall or the box, capped
    /// at `max`. The disc is assumed clear at the start.
    pub fn free_distance(&self, ox: f64, oy: f64, dx: f64, dy: f64, r: f64, max: f64) -> f64 {
        let t = walls_distance(ARENA_HALF - r, ox, oy, dx, dy, max);
        t.min(self.box_distance(ox, oy, dx, dy, r)).max(0.0)
    }

    /// How far a disc of radius `r` centred at `(ox, oy)` can move along the
    /// unit direction `(dx, dy)` before it touches the box (walls ignored):
    /// a ray cast against the box inflated by `r`. Infinity if it never does;
    /// `0` if the disc already overlaps the box.
    pub fn box_distance(&self, ox: f64, oy: f64, dx: f64, dy: f64, r: f64) -> f64 {
        // The box inflated by r: two rectangles and four corner circles.
        let b = self.obstacle;
        let mut t = f64::INFINITY;
        let wide = Rect {
            x_min: b.x_min - r,
            x_max: b.x_max + r,
            ..b
        };
        let tall = Rect {
            y_min: b.y_min - r,
            y_max: b.y_max + r,
            ..b
        };
        t = t.min(wide.ray_hit(ox, oy, dx, dy));
        t = t.min(tall.ray_hit(ox, oy, dx, dy));
        for (cx, cy) in [
            (b.x_min, b.y_min),
            (b.x_max, b.y_min),
            (b.x_min, b.y_max),
            (b.x_max, b.y_max),
        ] {
            t = t.min(ray_circle(ox, oy, dx, dy, cx, cy, r));
        }
        t
    }
}

/// First `t >= 0` where the ray `o + t·d` (`d` unit) enters the circle of
/// radius `r` at `c`, or infinity. `0` if `o` is inside.
fn ray_circle(ox: f64, oy: f64, dx: f64, dy: f64, cx: f64, cy: f64, r: f64) -> f64 {
    let (fx, fy) = (ox - cx, oy - cy);
    let c = fx * fx + fy * fy - r * r;
    if c <= 0.0 {
        return 0.0;
    }
    let b = fx * dx + fy * dy;
    if b >= 0.0 {
        return f64::INFINITY;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        f64::INFINITY
    } else {
        -b - disc.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.0285;

    #[test]
    fn overlap_with_walls_and_box() {
        let w = World::new(0.5);
        assert!(w.overlap(-0.8, -0.8, R).is_none());
        let c = w.overlap(0.98, 0.0, R).unwrap();
        assert_eq!((c.x, c.y), (1.0, 0.0));
        assert!((c.depth - (R - 0.02)).abs() < 1e-12);
        let c = w.overlap(0.51, 0.2, R).unwrap();
        assert_eq!((c.x, c.y), (0.5, 0.2));
        // Near the box corner, diagonally: clear at distance > R.
        let d = 0.03 / 2f64.sqrt();
        assert!(w.overlap(0.5 + d, -0.5 - d, R).is_none());
        let d = 0.02 / 2f64.sqrt();
        let c = w.overlap(0.5 + d, -0.5 - d, R).unwrap();
        assert_eq!((c.x, c.y), (0.5, -0.5));
        // Touching is clear.
        assert!(w.overlap(-1.0 + R + 1e-12, 0.0, R).is_none());
    }

    #[test]
    fn rays_hit_walls_and_box() {
        let w = World::new(0.5);
        assert!((w.ray(0.9, 0.0, 1.0, 0.0, 5.0) - 0.1).abs() < 1e-12);
        assert!((w.ray(-0.9, 0.0, 1.0, 0.0, 5.0) - 0.4).abs() < 1e-12);
        assert!((w.ray(0.0, -0.9, 0.0, 1.0, 5.0) - 0.4).abs() < 1e-12);
        assert_eq!(w.ray(0.0, -0.9, 0.0, 1.0, 0.05), 0.05);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((w.ray(-0.9, -0.9, s, s, 5.0) - 0.4 * 2f64.sqrt()).abs() < 1e-12);
        // Missing the box, hitting the wall.
        assert!((w.ray(0.7, -0.9, 0.0, 1.0, 5.0) - 1.9).abs() < 1e-12);
    }

    #[test]
    fn free_distance_clips_at_obstacles() {
        let w = World::new(0.5);
        assert!((w.free_distance(-0.95 + R, 0.0, -1.0, 0.0, R, 0.1) - 0.05).abs() < 1e-12);
        assert_eq!(w.free_distance(0.0, -0.8, 0.0, -1.0, R, 0.1), 0.1);
        assert!((w.free_distance(0.0, -0.56, 0.0, 1.0, R, 0.1) - (0.06 - R)).abs() < 1e-12);
        // Towards the corner along the diagonal: stops at distance R from it.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let t = w.free_distance(0.6, -0.6, -s, s, R, 1.0);
        assert!((t - (0.1 * 2f64.sqrt() - R)).abs() < 1e-12);
        // Grazing past the corner circle.
        let t = w.free_distance(0.5 + R + 1e-6, -0.7, 0.0, 1.0, R, 5.0);
        assert!((t - (1.7 - R)).abs() < 1e-9);
    }
}
