//! The fast camera renderer: YUYV frames of a [`Scene`] seen by a posed [`Camera`] on a robot
//! at a field [`Pose`], with lighting, sensor noise and motion blur.
//!
//! How: the image is cut into blocks of [`BLOCK`] × [`BLOCK`] pixels. The lens's rays at the
//! blocks' corners are computed once per lens ([`Lens::unproject`]); per frame they are turned
//! into the field frame (trunk attitude, gaze, mount, heading: one rotation), and a pixel's ray
//! is the bilinear blend of its block's four corner rays (within 0.03 px of the exact ray, since
//! the lens's rays bend little over 8 pixels). A blended ray is a positive combination of the
//! corner rays, so its ground point lies in the convex hull of the corners' ground points and
//! it lies in the cone they span. This makes culling exact:
//! - each primitive's bounding spheres are projected to pixel boxes (an annular sector of the
//!   fisheye, plus a margin), and a block only looks at the primitives whose box touches it;
//! - a block without primitives whose four corners look above the horizon is background, and
//!   one whose corners' ground points span a box that no line or mark touches is plain carpet
//!   (or floor beyond it): it is filled without tracing a ray;
//! - every other pixel is traced ([`trace::trace`], the one implementation of what a ray sees,
//!   which `synth.rs` also uses per pixel) against its block's primitives and ground features.
//!
//! Each block row is drawn clean into a band of [`BLOCK`] image rows; the band is then smeared
//! horizontally (motion blur: a box filter of [`Effects::blur`] pixels, only where the colour
//! changes), and written to the frame with noise from a precomputed Gaussian texture read at a
//! seeded random offset per row (two saturating byte operations per sample).
//!
//! Guarantees: deterministic for the scene, the pose, the camera and the effects; after
//! [`Renderer::new`] a frame allocates nothing; colours stay inside the default calibration
//! (materials' shades in [0.85, 1], lighting clamped to [0.94, 1.05], noise σ ≤ 4 levels
//! clamped at 3σ).

pub mod effects;
pub mod scene;
pub mod trace;

use nalgebra::{Matrix3, Vector2, Vector3};

pub use effects::{Effects, NOISE_SIGMA};
use scene::MATERIALS;
pub use scene::{FieldLayout, GoalLayout, Material, PlainPole, Pose, Scene, SceneBall, ScenePole, SceneRobot};
use trace::{Ground, Prims, V3};

use crate::camera::{Camera, Lens, MAX_THETA};
use crate::frame::Frame;

/// Side of the image blocks, pixels.
pub const BLOCK: usize = 8;
/// Side of the smallest cells a block is split into before its pixels are traced.
const SMALL_CELL: usize = 4;

/// Extra pixels around a primitive's projected box (for the blended rays' error and rounding).
const BOX_MARGIN: f32 = 1.5;

/// How a block was drawn, for the motion blur.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Drawn {
    Uniform(Material),
    Traced,
}

/// Per-frame counts, for the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    pub blocks: usize,
    /// Blocks filled with one material without tracing.
    pub filled: usize,
    /// Pixels traced in blocks with primitives, on the ground near lines and marks, and across
    /// the horizon.
    pub traced_prims: usize,
    pub traced_ground: usize,
    pub traced_horizon: usize,
    pub prims: usize,
}

/// Reusable buffers and the lens's corner rays; one renderer serves every camera with its lens.
#[derive(Debug)]
pub struct Renderer {
    lens: Lens,
    /// Blocks across and down.
    blocks_x: usize,
    blocks_y: usize,
    /// Corner rays in the optical frame, (blocks_x + 1) × (blocks_y + 1), row by row.
    corner_rays: Vec<V3>,
    /// The same in the field frame, for the current frame.
    corner_dirs: Vec<V3>,
    /// Primitives touching each block.
    block_prims: Vec<u64>,
    /// The bounding spheres relative to the optical centre, for the current frame.
    spheres: Vec<[f32; 4]>,
    /// Rays whose depression slope (−z / |xy|) is below this meet the ground beyond the carpet.
    far_slope: f32,
    prims: Prims,
    ground: Ground,
    /// The largest θ of any pixel (the image corners).
    max_theta: f32,
    /// One block row of clean YUYV, and a copy of one row for the blur.
    band: Vec<u8>,
    row_copy: Vec<u8>,
    drawn: Vec<Drawn>,
    /// YUYV of each pair of materials under the frame's lighting, `[first * MATERIALS + second]`.
    pairs: [[u8; 4]; MATERIALS * MATERIALS],
    noise: effects::NoiseTexture,
    pub stats: RenderStats,
}

impl Renderer {
    /// A renderer for frames of `lens`.
    pub fn new(lens: Lens) -> Renderer {
        let (w, h) = (lens.width, lens.height);
        let (blocks_x, blocks_y) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
        let mut corner_rays = Vec::with_capacity((blocks_x + 1) * (blocks_y + 1));
        for j in 0..=blocks_y {
            for i in 0..=blocks_x {
                // Corner (i, j) is the centre of pixel (BLOCK·i, BLOCK·j).
                let px = Vector2::new((BLOCK * i) as f64 + 0.5, (BLOCK * j) as f64 + 0.5);
                let r = lens.unproject(px);
                corner_rays.push(V3::new(r.x as f32, r.y as f32, r.z as f32));
            }
        }
        let corner = Vector2::new(lens.cx / lens.fx, lens.cy / lens.fy).norm() as f32;
        Renderer {
            lens,
            blocks_x,
            blocks_y,
            corner_dirs: corner_rays.clone(),
            corner_rays,
            block_prims: vec![0; blocks_x * blocks_y],
            spheres: Vec::with_capacity(trace::MAX_ALL_SPHERES),
            far_slope: 0.0,
            prims: Prims::default(),
            ground: Ground::default(),
            max_theta: corner + 0.02,
            band: vec![0; BLOCK * w * 2],
            row_copy: vec![0; w * 2],
            drawn: vec![Drawn::Traced; blocks_x],
            pairs: [[0; 4]; MATERIALS * MATERIALS],
            noise: effects::NoiseTexture::new(NOISE_SIGMA),
            stats: RenderStats::default(),
        }
    }

    pub fn lens(&self) -> Lens {
        self.lens
    }

    /// Draws what `camera` (posed on the robot: attitude, gaze) on a robot at `pose` sees of
    /// `scene` into `frame` (of the lens's size), with `effects`.
    pub fn render(&mut self, scene: &Scene, pose: Pose, camera: &Camera, effects: &Effects, frame: &mut Frame) {
        let (w, h) = (self.lens.width, self.lens.height);
        assert_eq!((frame.width(), frame.height()), (w, h), "the frame has the renderer's lens size");
        let (m, o) = field_from_optical(pose, camera);
        for (dir, ray) in self.corner_dirs.iter_mut().zip(&self.corner_rays) {
            *dir = rotate(&m, *ray);
        }
        trace::compile(scene, &mut self.prims);
        self.ground = Ground::of(scene);
        self.cull(&m, o);
        let (hx, hy) = (self.ground.half_x, self.ground.half_y);
        let reach = ((hx + o.x.abs()).powi(2) + (hy + o.y.abs()).powi(2)).sqrt();
        self.far_slope = o.z / reach;
        self.light(effects.lighting);
        self.stats =
            RenderStats { blocks: self.blocks_x * self.blocks_y, prims: self.prims.len(), ..Default::default() };
        let mut rows = effects::RowOffsets::new(effects.noise_seed);
        for by in 0..self.blocks_y {
            for bx in 0..self.blocks_x {
                self.drawn[bx] = self.block(bx, by, o);
            }
            let band_rows = BLOCK.min(h - by * BLOCK);
            if effects.blur >= 2.0 {
                self.blur(band_rows, effects.blur);
            }
            for r in 0..band_rows {
                let clean = &self.band[r * 2 * w..(r + 1) * 2 * w];
                let out = &mut frame.data_mut()[(by * BLOCK + r) * 2 * w..(by * BLOCK + r + 1) * 2 * w];
                if effects.noisy {
                    self.noise.add(clean, out, rows.next());
                } else {
                    out.copy_from_slice(clean);
                }
            }
        }
    }

    /// Sets each block's mask of the primitives whose projected bounding spheres touch it.
    #[inline(never)]
    fn cull(&mut self, m: &[[f32; 3]; 3], o: V3) {
        self.block_prims.fill(0);
        self.spheres.clear();
        for s in self.prims.spheres.as_slice() {
            let [x, y, z, r] = s.sphere;
            self.spheres.push([x - o.x, y - o.y, z - o.z, r]);
        }
        let full = [0.0, self.lens.width as f32, 0.0, self.lens.height as f32];
        {
            // Each sphere marks its own blocks: a union box would be loose for long parts seen
            // obliquely (crossbars, walls).
            for s in self.prims.spheres.as_slice() {
                let k = s.prim;
                let Some(b) = sphere_box(&self.lens, self.max_theta, m, o, s.sphere) else { continue };
                if b[1] < 0.0 || b[0] >= full[1] || b[3] < 0.0 || b[2] >= full[3] {
                    continue;
                }
                let clip = |v: f32, hi: f32| v.clamp(0.0, hi - 1.0) as usize;
                let (x0, x1) = (clip(b[0], full[1]) / BLOCK, clip(b[1], full[1]) / BLOCK);
                let (y0, y1) = (clip(b[2], full[3]) / BLOCK, clip(b[3], full[3]) / BLOCK);
                for by in y0..=y1 {
                    for mask in &mut self.block_prims[by * self.blocks_x + x0..=by * self.blocks_x + x1] {
                        *mask |= 1 << k;
                    }
                }
            }
        }
    }

    /// The YUYV of every pair of materials under `lighting`.
    fn light(&mut self, lighting: f64) {
        let lighting = lighting.clamp(effects::LIGHTING[0], effects::LIGHTING[1]);
        let lit = Material::ALL.map(|m| m.lit(lighting));
        let byte = |x: f64| x.round().clamp(0.0, 255.0) as u8;
        for (a, la) in lit.iter().enumerate() {
            for (b, lb) in lit.iter().enumerate() {
                self.pairs[a * MATERIALS + b] =
                    [byte(la[0]), byte(0.5 * (la[1] + lb[1])), byte(lb[0]), byte(0.5 * (la[2] + lb[2]))];
            }
        }
    }

    fn corner(&self, i: usize, j: usize) -> V3 {
        self.corner_dirs[j * (self.blocks_x + 1) + i]
    }

    /// Draws block (bx, by) into the band.
    fn block(&mut self, bx: usize, by: usize, o: V3) -> Drawn {
        let c = [self.corner(bx, by), self.corner(bx + 1, by), self.corner(bx, by + 1), self.corner(bx + 1, by + 1)];
        let prims = self.block_prims[by * self.blocks_x + bx];
        match self.cell(bx * BLOCK, 0, BLOCK, c, o, prims) {
            Some(m) => {
                self.stats.filled += 1;
                Drawn::Uniform(m)
            }
            None => Drawn::Traced,
        }
    }

    /// Draws the square cell of `size` pixels at column `x0`, band row `r0`, whose corner rays
    /// are `c` (top left, top right, bottom left, bottom right), with the primitives of `prims`
    /// possibly in it. Returns its material if it was filled with one.
    ///
    /// A cell is filled without tracing when no primitive's bounding spheres meet its cone of
    /// rays and its rays miss the carpet or see it without a line or mark; or when one primitive
    /// alone meets its cone and the four corner rays meet it first on one part: being convex, it
    /// is met by every ray between them, and nothing else can be in front of it. Otherwise a cell
    /// of [`BLOCK`] pixels is split in four, and a smaller one is traced pixel by pixel.
    #[inline(never)]
    fn cell(&mut self, x0: usize, r0: usize, size: usize, c: [V3; 4], o: V3, prims: u64) -> Option<Material> {
        if x0 >= self.lens.width {
            // Beyond a last, partial block.
            return Some(Material::Background);
        }
        let prims = if prims != 0 { self.in_cone(prims, c) } else { 0 };
        let mut features = self.ground.all();
        let mut edge = true;
        if prims == 0 {
            // Rays no steeper than the steepest corner ray (within 1 %: the corners are at most
            // 2° apart) that are too shallow to reach the carpet see the floor beyond it, or the sky.
            let far2 = self.far_slope * self.far_slope;
            let shallow = |d: &V3| d.z >= 0.0 || d.z * d.z * 1.0201 < far2 * (d.x * d.x + d.y * d.y);
            if c.iter().all(shallow) {
                return Some(self.fill(x0, r0, size, Material::Background));
            }
        }
        if c.iter().all(|d| d.z < 0.0) {
            // The ground points of the cell's rays lie in the hull of the corners' ground points.
            let g = c.map(|d| {
                let t = -o.z / d.z;
                (o.x + t * d.x, o.y + t * d.y)
            });
            let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (g[0].0, g[0].0, g[0].1, g[0].1);
            for p in &g[1..] {
                (x_lo, x_hi, y_lo, y_hi) = (x_lo.min(p.0), x_hi.max(p.0), y_lo.min(p.1), y_hi.max(p.1));
            }
            features = self.ground.touching(x_lo, x_hi, y_lo, y_hi);
            let (hx, hy) = (self.ground.half_x, self.ground.half_y);
            let inside = x_lo >= -hx && x_hi <= hx && y_lo >= -hy && y_hi <= hy;
            let outside = x_lo > hx || x_hi < -hx || y_lo > hy || y_hi < -hy;
            if prims == 0 && outside {
                return Some(self.fill(x0, r0, size, Material::Background));
            }
            if prims == 0 && inside && features == 0 {
                return Some(self.fill(x0, r0, size, Material::Carpet));
            }
            edge = !inside;
        }
        if prims.is_power_of_two() {
            let seen = c.map(|d| trace::trace(&self.prims, prims, &self.ground, features, edge, o, d));
            if seen[0].surface != 0 && seen.iter().all(|s| *s == seen[0]) {
                return Some(self.fill(x0, r0, size, seen[0].material));
            }
        }
        if size > SMALL_CELL {
            let h = size / 2;
            let mid = |a: V3, b: V3| lerp(a, b, 0.5);
            let (top, bottom, left, right) = (mid(c[0], c[1]), mid(c[2], c[3]), mid(c[0], c[2]), mid(c[1], c[3]));
            let centre = mid(top, bottom);
            self.cell(x0, r0, h, [c[0], top, left, centre], o, prims);
            self.cell(x0 + h, r0, h, [top, c[1], centre, right], o, prims);
            self.cell(x0, r0 + h, h, [left, centre, c[2], bottom], o, prims);
            self.cell(x0 + h, r0 + h, h, [centre, right, bottom, c[3]], o, prims);
            return None;
        }
        if prims == 0 {
            self.stats.traced_ground += size * size;
        } else {
            self.stats.traced_prims += size * size;
        }
        self.traced(x0, r0, size, c, o, prims, features, edge);
        None
    }

    /// The primitives of `mask` with a bounding sphere that meets the cone of the corner rays
    /// `c` (top left, top right, bottom left, bottom right); every ray of the cell lies in it.
    #[inline(never)]
    fn in_cone(&self, mask: u64, c: [V3; 4]) -> u64 {
        let centre = V3::new(
            c[0].x + c[1].x + c[2].x + c[3].x,
            c[0].y + c[1].y + c[2].y + c[3].y,
            c[0].z + c[1].z + c[2].z + c[3].z,
        );
        let cross = |a: V3, b: V3| V3::new(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
        let dot = |a: V3, b: V3| a.x * b.x + a.y * b.y + a.z * b.z;
        let centre_len = dot(centre, centre).sqrt();
        // The side planes, around the cell, with normals of unit length pointing inward.
        let planes = [(c[0], c[1]), (c[1], c[3]), (c[3], c[2]), (c[2], c[0])].map(|(a, b)| {
            let n = cross(a, b);
            let len = dot(n, n).sqrt().max(1e-12);
            let sign = if dot(n, centre) < 0.0 { -1.0 } else { 1.0 };
            V3::new(sign * n.x / len, sign * n.y / len, sign * n.z / len)
        });
        let mut out = 0u64;
        let mut bits = mask;
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let prim = &self.prims.list.as_slice()[k];
            let meets = self.spheres[prim.first_sphere as usize..prim.end_sphere as usize].iter().any(|s| {
                let v = V3::new(s[0], s[1], s[2]);
                // In front of the camera, and not wholly outside a side plane.
                dot(v, centre) > -s[3] * centre_len && planes.iter().all(|n| dot(*n, v) >= -s[3])
            });
            if meets {
                out |= 1 << k;
            }
        }
        out
    }

    /// Fills the cell of `size` pixels at column `x0`, band row `r0` with one material.
    fn fill(&mut self, x0: usize, r0: usize, size: usize, material: Material) -> Material {
        let w = self.lens.width;
        let pair = self.pairs[material as usize * (MATERIALS + 1)];
        let mut pattern = [0u8; 2 * BLOCK];
        for p in pattern.chunks_exact_mut(4) {
            p.copy_from_slice(&pair);
        }
        let bytes = 2 * ((x0 + size).min(w) - x0);
        for r in r0..r0 + size {
            let at = r * 2 * w + 2 * x0;
            self.band[at..at + bytes].copy_from_slice(&pattern[..bytes]);
        }
        material
    }

    /// Traces every pixel of the cell of `size` pixels at column `x0`, band row `r0` (corner
    /// rays `c`).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn traced(&mut self, x0: usize, r0: usize, size: usize, c: [V3; 4], o: V3, prims: u64, features: u32, edge: bool) {
        let w = self.lens.width;
        let x1 = (x0 + size).min(w);
        let n = x1 - x0;
        let scale = 1.0 / size as f32;
        for r in 0..size {
            let f = r as f32 * scale;
            let left = lerp(c[0], c[2], f);
            let right = lerp(c[1], c[3], f);
            let step = V3::new((right.x - left.x) * scale, (right.y - left.y) * scale, (right.z - left.z) * scale);
            let mut mats = [Material::Background; BLOCK];
            let mut d = left;
            for m in mats.iter_mut().take(n) {
                *m = if prims == 0 {
                    if d.z < 0.0 {
                        let t = -o.z / d.z;
                        self.ground.material(o.x + t * d.x, o.y + t * d.y, features, edge)
                    } else {
                        Material::Background
                    }
                } else {
                    trace::trace(&self.prims, prims, &self.ground, features, edge, o, d).material
                };
                d = V3::new(d.x + step.x, d.y + step.y, d.z + step.z);
            }
            let row = &mut self.band[(r0 + r) * 2 * w + 2 * x0..(r0 + r) * 2 * w + 2 * x1];
            for (p, pair) in row.chunks_exact_mut(4).zip(mats.chunks_exact(2)) {
                p.copy_from_slice(&self.pairs[pair[0] as usize * MATERIALS + pair[1] as usize]);
            }
        }
    }

    /// Smears the band's first `rows` rows horizontally by a box filter of `width` pixels, only
    /// around the pixels whose colour differs from their left neighbour's (which lie in traced
    /// blocks or on the edge of a uniform block unlike its left neighbour).
    fn blur(&mut self, rows: usize, width: f64) {
        let w = self.lens.width;
        let k = (width.round() as usize).clamp(2, 64);
        for r in 0..rows {
            let row = &mut self.band[r * 2 * w..(r + 1) * 2 * w];
            self.row_copy.copy_from_slice(row);
            let src = &self.row_copy;
            let differs = |x: usize| {
                let (p, q) = (4 * (x / 2), 4 * ((x - 1) / 2));
                src[2 * x] != src[2 * x - 2] || src[p + 1] != src[q + 1] || src[p + 3] != src[q + 3]
            };
            // Pixels below `done` are filtered already.
            let mut done = 0;
            for bx in 0..self.blocks_x {
                let same_as_left = match (self.drawn[bx], bx.checked_sub(1).map(|a| self.drawn[a])) {
                    (Drawn::Uniform(m), Some(Drawn::Uniform(l))) => m == l,
                    (Drawn::Uniform(_), None) => true,
                    _ => false,
                };
                if same_as_left {
                    continue;
                }
                for x in (bx * BLOCK).max(1)..((bx + 1) * BLOCK).min(w) {
                    if differs(x) {
                        let (lo, hi) = (x.saturating_sub(k).max(done), (x + k).min(w));
                        if lo < hi {
                            effects::box_filter(src, row, lo, hi, k);
                            done = hi;
                        }
                    }
                }
            }
        }
    }
}

/// The field frame's rotation from the optical frame and the optical centre in the field.
pub fn field_from_optical(pose: Pose, camera: &Camera) -> ([[f32; 3]; 3], V3) {
    let (s, c) = pose.theta.sin_cos();
    let turn = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    let rotation = turn * camera.rotation;
    let m = std::array::from_fn(|i| std::array::from_fn(|j| rotation[(i, j)] as f32));
    let o = pose.to_field(camera.position);
    (m, V3::new(o.x as f32, o.y as f32, o.z as f32))
}

#[inline]
fn rotate(m: &[[f32; 3]; 3], v: V3) -> V3 {
    V3::new(
        m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
        m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
        m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
    )
}

#[inline]
fn lerp(a: V3, b: V3, f: f32) -> V3 {
    V3::new(a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f, a.z + (b.z - a.z) * f)
}

/// The pixel box [x0, x1, y0, y1] that contains the image of the sphere `s` (x, y, z, r in the
/// field frame) through `lens`, from the camera at `o` turned by `m` (field from optical); `None`
/// if the sphere lies outside every pixel's direction (beyond `max_theta` from the axis).
fn sphere_box(lens: &Lens, max_theta: f32, m: &[[f32; 3]; 3], o: V3, s: [f32; 4]) -> Option<[f32; 4]> {
    let v = V3::new(s[0] - o.x, s[1] - o.y, s[2] - o.z);
    // The optical frame is the transpose.
    let q = V3::new(
        m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z,
        m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
        m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z,
    );
    let r = s[3];
    let dist2 = q.x * q.x + q.y * q.y + q.z * q.z;
    let (fx, fy, cx, cy) = (lens.fx as f32, lens.fy as f32, lens.cx as f32, lens.cy as f32);
    let whole = [f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY];
    if dist2 <= (1.01 * r) * (1.01 * r) {
        return Some(whole);
    }
    let dist = dist2.sqrt();
    let rho = q.x.hypot(q.y);
    let theta = rho.atan2(q.z);
    let alpha = (r / dist).min(1.0).asin();
    let (t1, t2) = ((theta - alpha).max(0.0), (theta + alpha).min(MAX_THETA as f32));
    if t1 > max_theta {
        return None;
    }
    let (mut lo, mut hi) = ((f32::INFINITY, f32::INFINITY), (f32::NEG_INFINITY, f32::NEG_INFINITY));
    let mut add = |t: f32, phi: f32| {
        let (sp, cp) = phi.sin_cos();
        let (u, v) = (cx + fx * t * cp, cy + fy * t * sp);
        lo = (lo.0.min(u), lo.1.min(v));
        hi = (hi.0.max(u), hi.1.max(v));
    };
    if theta <= alpha {
        // The sphere's cone holds the optical axis: every azimuth.
        for k in 0..4 {
            add(t2, k as f32 * std::f32::consts::FRAC_PI_2);
        }
        add(0.0, 0.0);
    } else {
        let phi = q.y.atan2(q.x);
        let dphi = (alpha.sin() / theta.sin()).min(1.0).asin();
        for t in [t1, t2] {
            add(t, phi - dphi);
            add(t, phi + dphi);
        }
        // The extreme azimuths (the axes' directions) that the sector spans.
        for k in -4i32..=4 {
            let a = k as f32 * std::f32::consts::FRAC_PI_2;
            if a > phi - dphi && a < phi + dphi {
                add(t2, a);
                add(t1, a);
            }
        }
    }
    Some([lo.0 - BOX_MARGIN, hi.0 + BOX_MARGIN, lo.1 - BOX_MARGIN, hi.1 + BOX_MARGIN])
}

/// The reference: every pixel's exact ray (through [`Camera::ray`]'s lens model) traced against
/// the whole scene, without blocks or culling. Returns each pixel's material, row by row.
pub fn reference_materials(scene: &Scene, pose: Pose, camera: &Camera) -> Vec<Material> {
    let (m, o) = field_from_optical(pose, camera);
    let mut prims = Prims::default();
    trace::compile(scene, &mut prims);
    let ground = Ground::of(scene);
    let all_prims = prims.all();
    let lens = camera.lens;
    let mut out = Vec::with_capacity(lens.width * lens.height);
    for y in 0..lens.height {
        for x in 0..lens.width {
            let r = lens.unproject(Vector2::new(x as f64 + 0.5, y as f64 + 0.5));
            let d = rotate(&m, V3::new(r.x as f32, r.y as f32, r.z as f32));
            out.push(trace::trace(&prims, all_prims, &ground, ground.all(), true, o, d).material);
        }
    }
    out
}

/// The pixel of a field point seen by `camera` on a robot at `pose` (for tests).
pub fn project(pose: Pose, camera: &Camera, p: Vector3<f64>) -> Option<Vector2<f64>> {
    let robot = pose.to_robot(p.xy());
    camera.project(Vector3::new(robot.x, robot.y, p.z))
}
