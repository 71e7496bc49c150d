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
//! Rays are traced [`LANES`] at a time ([`Rays`]), each step one operation on vectors of
//! lanes (`wide::f32x8`), without branches per lane.
//!
//! Guarantees: pure functions on `f32` values, no allocation; a ray that meets nothing is
//! [`Material::Background`]; ties go to the earlier primitive.

use wide::{CmpGe, CmpGt, CmpLe, CmpLt, f32x8};

use super::scene::{Material, Scene};
use crate::bounded::Bounded;

/// Largest number of primitives in one scene (a bit per primitive in the block masks).
pub const MAX_PRIMS: usize = 64;
/// Bounding spheres per primitive, and in all.
pub const MAX_SPHERES: usize = 24;
pub const MAX_ALL_SPHERES: usize = MAX_PRIMS * 8;
/// Size of the pieces bounding spheres cover, m (smaller: tighter culling, more spheres).
const PIECE: f32 = 0.15;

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
}

/// Pushes the bounding spheres of a vertical cylinder from z0 to z1: stacked spheres each
/// covering a slice about as high as the radius (so that thin tall poles stay thin and the
/// spheres stick out of the cylinder's sides by little).
fn cylinder_spheres(spheres: &mut Bounded<[f32; 4], MAX_SPHERES>, x: f32, y: f32, r: f32, z0: f32, z1: f32) {
    let n = (((z1 - z0) / r.max(0.03)).ceil() as usize).clamp(1, MAX_SPHERES);
    let h = (z1 - z0) / n as f32;
    for i in 0..n {
        let z = z0 + h * (i as f32 + 0.5);
        spheres.push([x, y, z, (r * r + 0.25 * h * h).sqrt() * 1.001]);
    }
}

/// Pushes spheres covering the box [x0, x1] × [y0, y1] × [z0, z1]: a grid of pieces of about
/// [`PIECE`] along its two longest sides (coarser if that needs more than [`MAX_SPHERES`]).
fn box_spheres(spheres: &mut Bounded<[f32; 4], MAX_SPHERES>, lo: [f32; 3], hi: [f32; 3]) {
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let mut axes = [0, 1, 2];
    axes.sort_by(|&a, &b| size[b].total_cmp(&size[a]));
    let (a, b) = (axes[0], axes[1]);
    let mut piece = PIECE;
    let count = |piece: f32| {
        let n = |len: f32| ((len / piece).ceil() as usize).max(1);
        (n(size[a]), n(size[b]))
    };
    while count(piece).0 * count(piece).1 > MAX_SPHERES {
        piece *= 1.25;
    }
    let (na, nb) = count(piece);
    let mut slice = size;
    slice[a] /= na as f32;
    slice[b] /= nb as f32;
    let radius = 0.5 * (slice[0] * slice[0] + slice[1] * slice[1] + slice[2] * slice[2]).sqrt() * 1.001;
    for i in 0..na {
        for j in 0..nb {
            let mut c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
            c[a] = lo[a] + slice[a] * (i as f32 + 0.5);
            c[b] = lo[b] + slice[b] * (j as f32 + 0.5);
            spheres.push([c[0], c[1], c[2], radius]);
        }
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
            box_spheres(s, [x - pr, -half, h - pr], [x + pr, half, h + pr])
        });
        if goal.wall_height > 0.0 {
            let (bx, hw, top) = (goal.back_x as f32, goal.half_width as f32, goal.wall_height as f32);
            push(Shape::WallX { x: bx, y0: -hw, y1: hw, top }, back, &|s| {
                box_spheres(s, [bx, -hw, 0.0], [bx, hw, top])
            });
            let (x0, x1) = (x.min(bx), x.max(bx));
            for y in [-hw, hw] {
                push(Shape::WallY { y, x0, x1, top }, side, &|s| box_spheres(s, [x0, y, 0.0], [x1, y, top]));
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

/// Rays traced at once.
pub const LANES: usize = 8;

/// [`LANES`] rays from one origin, as vectors of their coordinates (each step below is one
/// vector operation over the lanes: `wide` maps them to the CPU's SIMD instructions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rays {
    pub x: f32x8,
    pub y: f32x8,
    pub z: f32x8,
}

impl Rays {
    /// `first + k·step` in lane k.
    #[inline]
    pub fn along(first: V3, step: V3) -> Rays {
        let k = f32x8::new([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        Rays {
            x: f32x8::splat(first.x) + k * f32x8::splat(step.x),
            y: f32x8::splat(first.y) + k * f32x8::splat(step.y),
            z: f32x8::splat(first.z) + k * f32x8::splat(step.z),
        }
    }

    /// The given rays (at most [`LANES`]), the last repeated in the lanes left over.
    pub fn of(rays: &[V3]) -> Rays {
        let lane =
            |f: fn(&V3) -> f32| f32x8::new(std::array::from_fn(|k| f(&rays[k.min(rays.len().saturating_sub(1))])));
        Rays { x: lane(|d| d.x), y: lane(|d| d.y), z: lane(|d| d.z) }
    }
}

/// What each lane's ray met first: its distance (in units of its direction's length), its
/// material (`Material as u8`, as a float), and which surface it is (0: the ground or nothing;
/// else `1 + 4 · primitive + part`, the part being a cylinder's band 0 to 2, or 3 for its top
/// cap, as a float).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    pub t: f32x8,
    pub material: f32x8,
    pub surface: f32x8,
}

impl Seen {
    pub fn materials(&self) -> [u8; LANES] {
        self.material.to_array().map(|m| m as u8)
    }

    pub fn surfaces(&self) -> [u32; LANES] {
        self.surface.to_array().map(|m| m as u32)
    }

    /// Keeps each lane's new hit where `hit` is set and it is nearer.
    #[inline(always)]
    fn keep(&mut self, t: f32x8, hit: f32x8, material: f32x8, surface: f32x8) {
        let nearer = hit & t.cmp_lt(self.t);
        self.t = nearer.blend(t, self.t);
        self.material = nearer.blend(material, self.material);
        self.surface = nearer.blend(surface, self.surface);
    }
}

fn splat(v: f32) -> f32x8 {
    f32x8::splat(v)
}

/// The hits of the rays on primitive `index`.
#[inline]
fn hit(prim: &Prim, index: usize, o: V3, d: &Rays, seen: &mut Seen) {
    let id = splat((1 + 4 * index) as f32);
    let material = splat(f32::from(prim.material as u8));
    let zero = f32x8::ZERO;
    match prim.shape {
        Shape::None => {}
        Shape::Sphere { c, r } => {
            let (ox, oy, oz) = (o.x - c.x, o.y - c.y, o.z - c.z);
            let cc = splat(ox * ox + oy * oy + oz * oz - r * r);
            let a = d.x * d.x + d.y * d.y + d.z * d.z;
            let b = splat(ox) * d.x + splat(oy) * d.y + splat(oz) * d.z;
            let disc = b * b - a * cc;
            let t = (-b - disc.max(zero).sqrt()) / a;
            seen.keep(t, disc.cmp_ge(zero) & t.cmp_gt(zero), material, id);
        }
        Shape::Cylinder { cx, cy, r, top, bands, cap } => {
            let (ox, oy) = (o.x - cx, o.y - cy);
            let cc = splat(ox * ox + oy * oy - r * r);
            let a = (d.x * d.x + d.y * d.y).max(splat(1e-12));
            let b = splat(ox) * d.x + splat(oy) * d.y;
            let disc = b * b - a * cc;
            let side = (-b - disc.max(zero).sqrt()) / a;
            let z = splat(o.z) + side * d.z;
            let on_side = disc.cmp_ge(zero) & side.cmp_gt(zero) & z.cmp_ge(zero) & z.cmp_le(splat(top));
            let (upper, middle) = (z.cmp_gt(splat(bands[1].0)), z.cmp_gt(splat(bands[0].0)));
            let m = |m: Material| splat(f32::from(m as u8));
            let band_material = upper.blend(m(bands[2].1), middle.blend(m(bands[1].1), m(bands[0].1)));
            let part = (upper & splat(1.0)) + (middle & splat(1.0));
            let (t, hit, material, surface) = if o.z > top {
                // The top cap, seen from above.
                let tc = splat(top - o.z) / d.z.min(splat(-1e-12));
                let (px, py) = (splat(ox) + tc * d.x, splat(oy) + tc * d.y);
                let in_front = on_side.blend(tc.cmp_lt(side), f32x8::splat(f32::from_bits(u32::MAX)));
                let on_cap = d.z.cmp_lt(zero) & (px * px + py * py).cmp_le(splat(r * r)) & in_front;
                (
                    on_cap.blend(tc, side),
                    on_cap | on_side,
                    on_cap.blend(m(cap), band_material),
                    id + on_cap.blend(splat(3.0), part),
                )
            } else {
                (side, on_side, band_material, id + part)
            };
            seen.keep(t, hit, material, surface);
        }
        Shape::Bar { x, z, r, half } => {
            let (ox, oz) = (o.x - x, o.z - z);
            let cc = splat(ox * ox + oz * oz - r * r);
            let a = (d.x * d.x + d.z * d.z).max(splat(1e-12));
            let b = splat(ox) * d.x + splat(oz) * d.z;
            let disc = b * b - a * cc;
            let t = (-b - disc.max(zero).sqrt()) / a;
            let y = splat(o.y) + t * d.y;
            seen.keep(t, disc.cmp_ge(zero) & t.cmp_gt(zero) & y.abs().cmp_le(splat(half)), material, id);
        }
        Shape::WallX { x, y0, y1, top } => {
            let t = splat(x - o.x) / d.x;
            let (y, z) = (splat(o.y) + t * d.y, splat(o.z) + t * d.z);
            let inside = y.cmp_ge(splat(y0)) & y.cmp_le(splat(y1)) & z.cmp_ge(zero) & z.cmp_le(splat(top));
            seen.keep(t, t.cmp_gt(zero) & t.is_finite() & inside, material, id);
        }
        Shape::WallY { y, x0, x1, top } => {
            let t = splat(y - o.y) / d.y;
            let (x, z) = (splat(o.x) + t * d.x, splat(o.z) + t * d.z);
            let inside = x.cmp_ge(splat(x0)) & x.cmp_le(splat(x1)) & z.cmp_ge(zero) & z.cmp_le(splat(top));
            seen.keep(t, t.cmp_gt(zero) & t.is_finite() & inside, material, id);
        }
    }
}

impl Ground {
    /// What each ray sees of the ground: the distance (infinite above the horizon) and the
    /// material, testing only the features of `mask` (and the carpet's edge only if `edge`).
    #[inline]
    pub fn seen(&self, o: V3, d: &Rays, mask: u32, edge: bool) -> Seen {
        let zero = f32x8::ZERO;
        let down = d.z.cmp_lt(zero);
        let s = splat(-o.z) / d.z.min(splat(-1e-12));
        let t = down.blend(s, splat(f32::INFINITY));
        let s = down.blend(s, zero);
        let (gx, gy) = (splat(o.x) + s * d.x, splat(o.y) + s * d.y);
        let mut line = zero;
        if mask & RING != 0 {
            let r2 = gx * gx + gy * gy;
            line |= r2.cmp_ge(splat(self.ring[0])) & r2.cmp_le(splat(self.ring[1]));
        }
        let mut bits = mask & !RING;
        while bits != 0 {
            let r = self.rects[bits.trailing_zeros() as usize];
            bits &= bits - 1;
            line |= gx.cmp_ge(splat(r[0])) & gx.cmp_le(splat(r[1])) & gy.cmp_ge(splat(r[2])) & gy.cmp_le(splat(r[3]));
        }
        let m = |m: Material| splat(f32::from(m as u8));
        let on = line.blend(m(Material::Line), m(Material::Carpet));
        let on = if edge {
            let outside = gx.abs().cmp_gt(splat(self.half_x)) | gy.abs().cmp_gt(splat(self.half_y));
            outside.blend(m(Material::Background), on)
        } else {
            on
        };
        Seen { t, material: down.blend(on, m(Material::Background)), surface: zero }
    }
}

/// What the rays `o + t·d` meet first, among the primitives whose bit is set in `prims_mask`,
/// the ground features of `features_mask` and the carpet (its edge tested only if `edge`).
#[inline]
pub fn trace(prims: &Prims, prims_mask: u64, ground: &Ground, features_mask: u32, edge: bool, o: V3, d: &Rays) -> Seen {
    let mut seen = ground.seen(o, d, features_mask, edge);
    let mut bits = prims_mask;
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        hit(&prims.list.as_slice()[k], k, o, d, &mut seen);
    }
    seen
}

/// The material of a value of [`Seen::materials`].
pub fn material(value: u8) -> Material {
    Material::ALL.get(usize::from(value)).copied().unwrap_or(Material::Background)
}
