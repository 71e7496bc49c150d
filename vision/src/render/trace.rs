//! What a ray sees: the one implementation of "which surface, of which material, does the ray
//! `o + t·d` (field frame, t > 0) meet first". The fast renderer and the per-pixel reference
//! (`synth.rs`) both call [`trace`]; the fast one only hands it the primitives and ground
//! features its culling left (a culled one cannot be hit by that ray).
//!
//! The scene is compiled into [`Prims`] (up to [`MAX_PRIMS`] solid primitives: the ball as a
//! sphere, robots and poles as vertical cylinders with coloured bands, goal posts, crossbars as
//! horizontal cylinders, goal walls as rectangles) and [`Ground`] (the carpet as a rectangle,
//! lines and marks as white rectangles, the centre circle as a white ring). Each primitive
//! carries bounding spheres, which the renderer projects to cull it per image block.
//!
//! Guarantees: pure functions on `f32` values, no allocation; a ray that meets nothing is
//! [`Material::Background`]; ties go to the earlier primitive.

use nalgebra::Vector2;

use super::scene::{Material, Scene};
use crate::bounded::Bounded;

/// Largest number of primitives in one scene (a bit per primitive in the block masks).
pub const MAX_PRIMS: usize = 64;
/// Bounding spheres per primitive, and in all.
pub const MAX_SPHERES: usize = 12;
pub const MAX_ALL_SPHERES: usize = MAX_PRIMS * 4;

/// A plain 3-vector of `f32` (the per-pixel code avoids nalgebra's generic code, which is slow
/// in the unoptimised builds that run the tests).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3 {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl V3 {
    pub fn new(x: f32, y: f32, z: f32) -> V3 {
        V3 { x, y, z }
    }
}

/// A solid primitive's shape, field frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Shape {
    #[default]
    None,
    Sphere {
        c: V3,
        r: f32,
    },
    /// A vertical cylinder from the ground to `top`; its side is `bands[i].1` up to height
    /// `bands[i].0` (bottom band first), its top cap is `cap`.
    Cylinder {
        cx: f32,
        cy: f32,
        r: f32,
        top: f32,
        bands: [(f32, Material); 3],
        cap: Material,
    },
    /// A horizontal cylinder along y at (x, z), |y| ≤ `half`.
    Bar {
        x: f32,
        z: f32,
        r: f32,
        half: f32,
    },
    /// The rectangle x = `x`, y0 ≤ y ≤ y1, 0 ≤ z ≤ `top`.
    WallX {
        x: f32,
        y0: f32,
        y1: f32,
        top: f32,
    },
    /// The rectangle y = `y`, x0 ≤ x ≤ x1, 0 ≤ z ≤ `top`.
    WallY {
        y: f32,
        x0: f32,
        x1: f32,
        top: f32,
    },
}

/// A primitive: its shape and its material (for one-material shapes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Prim {
    pub shape: Shape,
    pub material: Material,
    /// Its bounding spheres: `Prims::spheres[first_sphere..end_sphere]`.
    pub first_sphere: u16,
    pub end_sphere: u16,
}

/// A bounding sphere (x, y, z, radius) of primitive `prim`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoundingSphere {
    pub sphere: [f32; 4],
    pub prim: u8,
}

/// The scene's primitives and their bounding spheres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prims {
    pub list: Bounded<Prim, MAX_PRIMS>,
    pub spheres: Bounded<BoundingSphere, MAX_ALL_SPHERES>,
}

impl Prims {
    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// A mask of every primitive.
    pub fn all(&self) -> u64 {
        if self.list.is_empty() { 0 } else { u64::MAX >> (64 - self.list.len()) }
    }
}

/// The carpet and its white features: rectangles (lines and marks, bit k of a feature mask for
/// rectangle k) and the centre circle's ring (bit [`RING`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ground {
    /// The carpet: |x| ≤ `half_x`, |y| ≤ `half_y`.
    pub half_x: f32,
    pub half_y: f32,
    /// x0, x1, y0, y1 of each white rectangle.
    pub rects: [[f32; 4]; MAX_RECTS],
    pub rect_count: usize,
    /// The ring's inner and outer radius, squared.
    pub ring: [f32; 2],
}

/// Largest number of white rectangles.
pub const MAX_RECTS: usize = 15;
/// The feature mask's bit of the centre circle.
pub const RING: u32 = 1 << 15;

impl Ground {
    /// The carpet of `scene`'s field with its lines (the touch lines, goal lines and the centre
    /// line), the centre circle and the three marks.
    pub fn of(scene: &Scene) -> Ground {
        let f = &scene.field;
        let (hl, hw, lw) = (f.half_length as f32, f.half_width as f32, 0.5 * f.line_width as f32);
        let (m, mark_x) = (0.5 * f.mark_size as f32, hl - f.penalty_mark_distance as f32);
        let list = [
            [-hl - lw, hl + lw, hw - lw, hw + lw],
            [-hl - lw, hl + lw, -hw - lw, -hw + lw],
            [-hl - lw, -hl + lw, -hw - lw, hw + lw],
            [hl - lw, hl + lw, -hw - lw, hw + lw],
            [-lw, lw, -hw, hw],
            [-m, m, -m, m],
            [-mark_x - m, -mark_x + m, -m, m],
            [mark_x - m, mark_x + m, -m, m],
        ];
        let mut rects = [[0.0; 4]; MAX_RECTS];
        rects[..list.len()].copy_from_slice(&list);
        let r = f.centre_circle_radius as f32;
        Ground {
            half_x: hl + f.border as f32,
            half_y: hw + f.border as f32,
            rects,
            rect_count: list.len(),
            ring: [(r - lw).max(0.0).powi(2), (r + lw).powi(2)],
        }
    }

    /// Every feature.
    pub fn all(&self) -> u32 {
        ((1u32 << self.rect_count) - 1) | RING
    }

    /// The features that may meet the box [x0, x1] × [y0, y1].
    #[inline]
    pub fn touching(&self, x0: f32, x1: f32, y0: f32, y1: f32) -> u32 {
        let mut mask = 0;
        for (k, r) in self.rects[..self.rect_count].iter().enumerate() {
            if x1 >= r[0] && x0 <= r[1] && y1 >= r[2] && y0 <= r[3] {
                mask |= 1 << k;
            }
        }
        // The box's nearest and farthest points from the centre mark.
        let near = |lo: f32, hi: f32| {
            if lo > 0.0 {
                lo
            } else if hi < 0.0 {
                -hi
            } else {
                0.0
            }
        };
        let (nx, ny) = (near(x0, x1), near(y0, y1));
        let (fx, fy) = (x0.abs().max(x1.abs()), y0.abs().max(y1.abs()));
        if nx * nx + ny * ny <= self.ring[1] && fx * fx + fy * fy >= self.ring[0] {
            mask |= RING;
        }
        mask
    }

    /// The material at ground point (x, y), testing only the features of `mask` (and the
    /// carpet's edge only if `edge`).
    #[inline]
    pub fn material(&self, x: f32, y: f32, mask: u32, edge: bool) -> Material {
        if edge && (x.abs() > self.half_x || y.abs() > self.half_y) {
            return Material::Background;
        }
        if mask & RING != 0 {
            let r2 = x * x + y * y;
            if r2 >= self.ring[0] && r2 <= self.ring[1] {
                return Material::Line;
            }
        }
        let mut bits = mask & !RING;
        while bits != 0 {
            let r = &self.rects[bits.trailing_zeros() as usize];
            if x >= r[0] && x <= r[1] && y >= r[2] && y <= r[3] {
                return Material::Line;
            }
            bits &= bits - 1;
        }
        Material::Carpet
    }
}

/// Pushes the bounding spheres of a vertical cylinder from z0 to z1: stacked spheres each
/// covering a slice of height at most about the radius (so that thin tall poles stay thin).
fn cylinder_spheres(spheres: &mut Bounded<[f32; 4], MAX_SPHERES>, x: f32, y: f32, r: f32, z0: f32, z1: f32) {
    let n = (((z1 - z0) / (2.0 * r.max(0.05))).ceil() as usize).clamp(1, MAX_SPHERES);
    let h = (z1 - z0) / n as f32;
    for i in 0..n {
        let z = z0 + h * (i as f32 + 0.5);
        spheres.push([x, y, z, (r * r + 0.25 * h * h).sqrt() * 1.001]);
    }
}

/// Pushes spheres covering the box [x0, x1] × [y0, y1] × [z0, z1] in `n` slices along its
/// longest side.
fn box_spheres(spheres: &mut Bounded<[f32; 4], MAX_SPHERES>, lo: [f32; 3], hi: [f32; 3], n: usize) {
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let axis = (0..3).max_by(|&a, &b| size[a].total_cmp(&size[b])).unwrap_or(0);
    let n = n.clamp(1, MAX_SPHERES);
    let mut slice = size;
    slice[axis] /= n as f32;
    let radius = 0.5 * (slice[0] * slice[0] + slice[1] * slice[1] + slice[2] * slice[2]).sqrt() * 1.001;
    for i in 0..n {
        let mut c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
        c[axis] = lo[axis] + slice[axis] * (i as f32 + 0.5);
        spheres.push([c[0], c[1], c[2], radius]);
    }
}

/// Compiles `scene` into primitives, in a fixed order: the ball, the goals (posts, crossbar,
/// walls), the landmark poles, the plain poles, the robots. Primitives beyond [`MAX_PRIMS`] are
/// dropped (and counted by the list).
pub fn compile(scene: &Scene, out: &mut Prims) {
    out.list.clear();
    out.spheres.clear();
    let mut push = |shape: Shape, material: Material, fill: &dyn Fn(&mut Bounded<[f32; 4], MAX_SPHERES>)| {
        let prim = out.list.len() as u8;
        let first_sphere = out.spheres.len() as u16;
        let mut spheres = Bounded::default();
        fill(&mut spheres);
        if out.spheres.len() + spheres.len() > MAX_ALL_SPHERES {
            return;
        }
        let end_sphere = first_sphere + spheres.len() as u16;
        if out.list.push(Prim { shape, material, first_sphere, end_sphere }) {
            for &sphere in spheres.as_slice() {
                out.spheres.push(BoundingSphere { sphere, prim });
            }
        }
    };
    if let Some(b) = scene.ball {
        let (x, y, r) = (b.pos.x as f32, b.pos.y as f32, b.radius as f32);
        push(Shape::Sphere { c: V3::new(x, y, r), r }, Material::Ball, &|s| {
            s.push([x, y, r, r * 1.001]);
        });
    }
    for goal in &scene.field.goals {
        let [post, back, side] = Material::goal(goal.colour);
        let (h, pr) = (goal.height as f32, goal.post_radius as f32);
        for p in goal.posts() {
            let (x, y) = (p.x as f32, p.y as f32);
            let bands = [(h, post); 3];
            push(Shape::Cylinder { cx: x, cy: y, r: pr, top: h, bands, cap: post }, post, &|s| {
                cylinder_spheres(s, x, y, pr, 0.0, h)
            });
        }
        let (x, half) = (goal.line_x as f32, (goal.half_width + 2.0 * goal.post_radius) as f32);
        push(Shape::Bar { x, z: h, r: pr, half }, post, &|s| {
            let n = ((2.0 * half) / (4.0 * pr.max(0.05))).ceil() as usize;
            box_spheres(s, [x - pr, -half, h - pr], [x + pr, half, h + pr], n)
        });
        if goal.wall_height > 0.0 {
            let (bx, hw, top) = (goal.back_x as f32, goal.half_width as f32, goal.wall_height as f32);
            push(Shape::WallX { x: bx, y0: -hw, y1: hw, top }, back, &|s| {
                box_spheres(s, [bx, -hw, 0.0], [bx, hw, top], (2.0 * hw / top).ceil() as usize)
            });
            let (x0, x1) = (x.min(bx), x.max(bx));
            for y in [-hw, hw] {
                push(Shape::WallY { y, x0, x1, top }, side, &|s| {
                    box_spheres(s, [x0, y, 0.0], [x1, y, top], ((x1 - x0) / top).ceil() as usize)
                });
            }
        }
    }
    for pole in &scene.poles {
        let (x, y, r, seg) = (pole.pos.x as f32, pole.pos.y as f32, pole.radius as f32, pole.segment as f32);
        let (outer, middle) = (Material::segment(pole.outer), Material::segment(pole.outer.other()));
        let bands = [(seg, outer), (2.0 * seg, middle), (3.0 * seg, outer)];
        push(Shape::Cylinder { cx: x, cy: y, r, top: 3.0 * seg, bands, cap: outer }, outer, &|s| {
            cylinder_spheres(s, x, y, r, 0.0, 3.0 * seg)
        });
    }
    for pole in &scene.plain_poles {
        let (x, y, r, h) = (pole.pos.x as f32, pole.pos.y as f32, pole.radius as f32, pole.height as f32);
        let m = if pole.dark { Material::Body } else { Material::Grey };
        push(Shape::Cylinder { cx: x, cy: y, r, top: h, bands: [(h, m); 3], cap: m }, m, &|s| {
            cylinder_spheres(s, x, y, r, 0.0, h)
        });
    }
    for robot in &scene.robots {
        let (x, y, r, h) = (robot.pos.x as f32, robot.pos.y as f32, robot.radius as f32, robot.height as f32);
        let marker = match robot.marker {
            crate::detect::Marker::Cyan => Material::Cyan,
            crate::detect::Marker::Magenta => Material::Magenta,
        };
        let (lo, hi) = ((robot.band[0] as f32).min(h), (robot.band[1] as f32).min(h));
        let bands = [(lo, Material::Body), (hi, marker), (h, Material::Body)];
        push(Shape::Cylinder { cx: x, cy: y, r, top: h, bands, cap: Material::BodyTop }, Material::Body, &|s| {
            cylinder_spheres(s, x, y, r, 0.0, h)
        });
    }
}

/// The nearest hit of the ray on `shape`: distance along `d` (in units of |d|), material, and
/// which part of the primitive it is (a cylinder's band 0 to 2, or 3 for its top cap; 0
/// otherwise).
#[inline]
pub fn hit(prim: &Prim, o: V3, d: V3) -> Option<(f32, Material, u8)> {
    match prim.shape {
        Shape::None => None,
        Shape::Sphere { c, r } => {
            let (ox, oy, oz) = (o.x - c.x, o.y - c.y, o.z - c.z);
            let a = d.x * d.x + d.y * d.y + d.z * d.z;
            let b = ox * d.x + oy * d.y + oz * d.z;
            let disc = b * b - a * (ox * ox + oy * oy + oz * oz - r * r);
            if disc < 0.0 {
                return None;
            }
            let t = (-b - disc.sqrt()) / a;
            (t > 0.0).then_some((t, prim.material, 0))
        }
        Shape::Cylinder { cx, cy, r, top, bands, cap } => {
            let (ox, oy) = (o.x - cx, o.y - cy);
            let mut best: Option<(f32, Material, u8)> = None;
            let a = d.x * d.x + d.y * d.y;
            if a > 1e-12 {
                let b = ox * d.x + oy * d.y;
                let disc = b * b - a * (ox * ox + oy * oy - r * r);
                if disc >= 0.0 {
                    let t = (-b - disc.sqrt()) / a;
                    let z = o.z + t * d.z;
                    if t > 0.0 && z >= 0.0 && z <= top {
                        let band = if z <= bands[0].0 {
                            0
                        } else if z <= bands[1].0 {
                            1
                        } else {
                            2
                        };
                        best = Some((t, bands[band].1, band as u8));
                    }
                }
            }
            if d.z < 0.0 && o.z > top {
                let t = (top - o.z) / d.z;
                let (px, py) = (ox + t * d.x, oy + t * d.y);
                if px * px + py * py <= r * r && best.is_none_or(|(bt, _, _)| t < bt) {
                    best = Some((t, cap, 3));
                }
            }
            best
        }
        Shape::Bar { x, z, r, half } => {
            let (ox, oz) = (o.x - x, o.z - z);
            let a = d.x * d.x + d.z * d.z;
            if a <= 1e-12 {
                return None;
            }
            let b = ox * d.x + oz * d.z;
            let disc = b * b - a * (ox * ox + oz * oz - r * r);
            if disc < 0.0 {
                return None;
            }
            let t = (-b - disc.sqrt()) / a;
            (t > 0.0 && (o.y + t * d.y).abs() <= half).then_some((t, prim.material, 0))
        }
        Shape::WallX { x, y0, y1, top } => {
            if d.x.abs() < 1e-12 {
                return None;
            }
            let t = (x - o.x) / d.x;
            let (y, z) = (o.y + t * d.y, o.z + t * d.z);
            (t > 0.0 && y >= y0 && y <= y1 && z >= 0.0 && z <= top).then_some((t, prim.material, 0))
        }
        Shape::WallY { y, x0, x1, top } => {
            if d.y.abs() < 1e-12 {
                return None;
            }
            let t = (y - o.y) / d.y;
            let (x, z) = (o.x + t * d.x, o.z + t * d.z);
            (t > 0.0 && x >= x0 && x <= x1 && z >= 0.0 && z <= top).then_some((t, prim.material, 0))
        }
    }
}

/// What a ray met: its material and which surface it is (0: the ground or nothing; else
/// `1 + 4 · primitive + part`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seen {
    pub material: Material,
    pub surface: u16,
}

/// What the ray `o + t·d` meets first, among the primitives whose bit is set in `prims_mask`,
/// the ground features of `features_mask` and the carpet (its edge tested only if `edge`).
#[inline]
pub fn trace(prims: &Prims, prims_mask: u64, ground: &Ground, features_mask: u32, edge: bool, o: V3, d: V3) -> Seen {
    let ground_t = if d.z < 0.0 { -o.z / d.z } else { f32::INFINITY };
    let mut best_t = ground_t;
    let mut best = Seen { material: Material::Background, surface: 0 };
    let mut bits = prims_mask;
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        if let Some((t, material, part)) = hit(&prims.list.as_slice()[k], o, d)
            && t < best_t
        {
            best_t = t;
            best = Seen { material, surface: 1 + 4 * k as u16 + u16::from(part) };
        }
    }
    if best.surface == 0 && ground_t.is_finite() {
        best.material = ground.material(o.x + ground_t * d.x, o.y + ground_t * d.y, features_mask, edge);
    }
    best
}

/// The field point a ground ray meets, for tests: `None` at or above the horizon.
pub fn ground_point(o: V3, d: V3) -> Option<Vector2<f64>> {
    (d.z < 0.0).then(|| {
        let t = -o.z / d.z;
        Vector2::new((o.x + t * d.x) as f64, (o.y + t * d.y) as f64)
    })
}
