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
use trace::{Ground, Prims, Rays, V3};

/// What the ground looks like to a block's rays (`Renderer::footprint`).
struct Footprint {
    features: u32,
    on_carpet: bool,
    beyond: bool,
}

use crate::camera::{Camera, Lens, MAX_THETA};
use crate::frame::Frame;

/// Side of the image blocks, pixels.
pub const BLOCK: usize = 8;
/// Rows drawn before blur and noise: two block rows, for the 2 × 2 blocks tested together.
const BAND: usize = 2 * BLOCK;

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
    /// Primitive tests made by the traced pixels.
    pub prim_tests: usize,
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
    /// Nearest and farthest distance of each primitive in the current cell's cone (`in_cone`).
    depth: [(f32, f32); trace::MAX_PRIMS],
    /// The bounding spheres relative to the optical centre, for the current frame.
    spheres: Vec<[f32; 4]>,
    /// Rays whose depression slope (−z / |xy|) is below this meet the ground beyond the carpet.
    far_slope: f32,
    prims: Prims,
    ground: Ground,
    /// The largest θ of any pixel (the image corners).
    max_theta: f32,
    /// Two block rows of clean YUYV, and a copy of one row for the blur.
    band: Vec<u8>,
    row_copy: Vec<u8>,
    /// How each block of the band was drawn: `[half * blocks_x + bx]`.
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
            depth: [(0.0, 0.0); trace::MAX_PRIMS],
            spheres: Vec::with_capacity(trace::MAX_ALL_SPHERES),
            far_slope: 0.0,
            prims: Prims::default(),
            ground: Ground::default(),
            max_theta: corner + 0.02,
            band: vec![0; BAND * w * 2],
            row_copy: vec![0; w * 2],
            drawn: vec![Drawn::Traced; 2 * blocks_x],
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
        for sy in 0..self.blocks_y.div_ceil(2) {
            for sx in 0..self.blocks_x.div_ceil(2) {
                if let Some(m) = self.super_cell(sx, sy, o) {
                    for (i, j) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        if 2 * sx + i < self.blocks_x {
                            self.drawn[j * self.blocks_x + 2 * sx + i] = Drawn::Uniform(m);
                        }
                    }
                    continue;
                }
                for (i, j) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (bx, by) = (2 * sx + i, 2 * sy + j);
                    if bx < self.blocks_x && by < self.blocks_y {
                        self.drawn[j * self.blocks_x + bx] = self.block(bx, by, o);
                    }
                }
            }
            let top = sy * BAND;
            let band_rows = BAND.min(h - top);
            if effects.blur >= 2.0 {
                self.blur(band_rows, effects.blur);
            }
            for r in 0..band_rows {
                let clean = &self.band[r * 2 * w..(r + 1) * 2 * w];
                let out = &mut frame.data_mut()[(top + r) * 2 * w..(top + r + 1) * 2 * w];
                if effects.noisy {
                    self.noise.add(clean, out, rows.next_offset());
                } else {
                    out.copy_from_slice(clean);
                }
            }
        }
    }

    /// Sets each block's mask of the primitives whose projected bounding spheres touch it.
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

    /// Fills the 2 × 2 blocks (2sx, 2sy) to (2sx + 1, 2sy + 1) with one material, if no
    /// primitive touches them and their nine corner rays show that all of their rays see the
    /// floor beyond the carpet, or the sky, or the carpet without a line or mark (each block's
    /// rays being blends of its own corners, the nine corners bound them all).
    fn super_cell(&mut self, sx: usize, sy: usize, o: V3) -> Option<Material> {
        let (bx, by) = (2 * sx, 2 * sy);
        if bx + 2 > self.blocks_x || by + 2 > self.blocks_y {
            return None;
        }
        let bw = self.blocks_x;
        let free = [by * bw + bx, by * bw + bx + 1, (by + 1) * bw + bx, (by + 1) * bw + bx + 1];
        if free.iter().any(|&b| self.block_prims[b] != 0) {
            return None;
        }
        let mut c = [V3::default(); 9];
        for (k, ray) in c.iter_mut().enumerate() {
            *ray = self.corner(bx + k % 3, by + k / 3);
        }
        let material = self.ground_only(&c, o)?;
        self.fill(bx * BLOCK, 0, BAND, material);
        self.stats.filled += 4;
        Some(material)
    }

    /// What the ground looks like to the rays blended from the corner rays `c`: the features
    /// their ground points may meet, whether they all lie on the carpet, or all beyond it
    /// (the ground points of blended rays lie in the hull of the corners' ground points).
    fn footprint(&self, c: &[V3], o: V3) -> Footprint {
        if !c.iter().all(|d| d.z < 0.0) {
            return Footprint { features: self.ground.all(), on_carpet: false, beyond: false };
        }
        let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) =
            (f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY);
        for d in c {
            let t = -o.z / d.z;
            let (x, y) = (o.x + t * d.x, o.y + t * d.y);
            (x_lo, x_hi, y_lo, y_hi) = (x_lo.min(x), x_hi.max(x), y_lo.min(y), y_hi.max(y));
        }
        let (hx, hy) = (self.ground.half_x, self.ground.half_y);
        Footprint {
            features: self.ground.touching(x_lo, x_hi, y_lo, y_hi),
            on_carpet: x_lo >= -hx && x_hi <= hx && y_lo >= -hy && y_hi <= hy,
            beyond: x_lo > hx || x_hi < -hx || y_lo > hy || y_hi < -hy,
        }
    }

    /// The one material every ray blended from the corner rays `c` sees if no primitive is in
    /// their way: they miss the carpet (too shallow for it, or above the horizon), or see it
    /// without a line or mark.
    fn ground_only(&self, c: &[V3], o: V3) -> Option<Material> {
        let far2 = self.far_slope * self.far_slope;
        // A blended ray is no steeper than the steepest corner ray (within 1 %: the corners of
        // two blocks are at most 4° apart).
        if c.iter().all(|d| d.z >= 0.0 || d.z * d.z * 1.0201 < far2 * (d.x * d.x + d.y * d.y)) {
            return Some(Material::Background);
        }
        let f = self.footprint(c, o);
        if f.beyond { Some(Material::Background) } else { (f.on_carpet && f.features == 0).then_some(Material::Carpet) }
    }

    /// Draws block (bx, by) into the band: filled with one material when its rays see one
    /// (see [`Renderer::ground_only`], and: the four corner rays meet one primitive first, on
    /// one part, and every other primitive whose bounding spheres meet the block's cone of rays
    /// lies wholly behind that primitive's spheres; being convex, the primitive is met by every
    /// ray between the corners, and nothing can be in front of it, not even the ground, which
    /// is below); traced pixel by pixel otherwise.
    fn block(&mut self, bx: usize, by: usize, o: V3) -> Drawn {
        let c = [self.corner(bx, by), self.corner(bx + 1, by), self.corner(bx, by + 1), self.corner(bx + 1, by + 1)];
        let (x0, r0) = (bx * BLOCK, (by % 2) * BLOCK);
        let mut prims = self.block_prims[by * self.blocks_x + bx];
        if prims != 0 {
            prims = self.in_cone(prims, c);
        }
        if prims == 0
            && let Some(m) = self.ground_only(&c, o)
        {
            self.stats.filled += 1;
            return Drawn::Uniform(self.fill(x0, r0, BLOCK, m));
        }
        let f = self.footprint(&c, o);
        let (features, edge) = (f.features, !f.on_carpet);
        if prims != 0 {
            let seen = trace::trace(&self.prims, prims, &self.ground, features, edge, o, &Rays::of(&c));
            let surfaces = seen.surfaces();
            let first = surfaces[0];
            if first != 0 && surfaces[..4].iter().all(|&s| s == first) {
                // Every primitive but the one met must lie wholly behind it in this cone.
                let met = ((first - 1) / 4) as usize;
                let far = self.depth[met].1;
                let mut others = prims & !(1 << met);
                let mut behind = true;
                while others != 0 && behind {
                    behind = self.depth[others.trailing_zeros() as usize].0 > far;
                    others &= others - 1;
                }
                if behind {
                    self.stats.filled += 1;
                    return Drawn::Uniform(self.fill(x0, r0, BLOCK, trace::material(seen.materials()[0])));
                }
            }
            self.stats.traced_prims += BLOCK * BLOCK;
            self.stats.prim_tests += BLOCK * BLOCK * prims.count_ones() as usize;
        } else {
            self.stats.traced_ground += BLOCK * BLOCK;
        }
        self.traced(x0, r0, c, o, prims, features, edge);
        Drawn::Traced
    }

    /// The primitives of `mask` with a bounding sphere that meets the cone of the corner rays
    /// `c` (top left, top right, bottom left, bottom right), in which every ray of the cell lies;
    /// `depth[k]` is set to the nearest and farthest distance from the optical centre of the
    /// spheres of primitive k that meet it.
    fn in_cone(&mut self, mask: u64, c: [V3; 4]) -> u64 {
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
            let (mut near, mut far) = (f32::INFINITY, f32::NEG_INFINITY);
            for s in &self.spheres[prim.first_sphere as usize..prim.end_sphere as usize] {
                let v = V3::new(s[0], s[1], s[2]);
                // In front of the camera, and not wholly outside a side plane.
                let meets = dot(v, centre) > -s[3] * centre_len
                    && dot(planes[0], v) >= -s[3]
                    && dot(planes[1], v) >= -s[3]
                    && dot(planes[2], v) >= -s[3]
                    && dot(planes[3], v) >= -s[3];
                if meets {
                    let d = dot(v, v).sqrt();
                    near = near.min(d - s[3]);
                    far = far.max(d + s[3]);
                }
            }
            if far >= near {
                out |= 1 << k;
                self.depth[k] = (near, far);
            }
        }
        out
    }

    /// Fills the square of `size` pixels ([`BLOCK`] or [`BAND`]) at column `x0`, band row `r0`
    /// with one material.
    fn fill(&mut self, x0: usize, r0: usize, size: usize, material: Material) -> Material {
        let w = self.lens.width;
        let pair = self.pairs[material as usize * (MATERIALS + 1)];
        let mut pattern = [0u8; 2 * BAND];
        for p in pattern.chunks_exact_mut(4) {
            p.copy_from_slice(&pair);
        }
        if x0 + size <= w && size == BLOCK {
            let pattern: [u8; 2 * BLOCK] = pattern[..2 * BLOCK].try_into().expect("a block row");
            for r in r0..r0 + BLOCK {
                let at = r * 2 * w + 2 * x0;
                self.band[at..at + 2 * BLOCK].copy_from_slice(&pattern);
            }
        } else {
            let bytes = 2 * ((x0 + size).min(w) - x0);
            for r in r0..r0 + size {
                let at = r * 2 * w + 2 * x0;
                self.band[at..at + bytes].copy_from_slice(&pattern[..bytes]);
            }
        }
        material
    }

    /// Traces every pixel of the block at column `x0`, band row `r0` (corner rays `c`), a row
    /// of [`LANES`](trace::LANES) pixels at a time.
    #[allow(clippy::too_many_arguments)]
    fn traced(&mut self, x0: usize, r0: usize, c: [V3; 4], o: V3, prims: u64, features: u32, edge: bool) {
        let w = self.lens.width;
        let x1 = (x0 + BLOCK).min(w);
        let scale = 1.0 / BLOCK as f32;
        for r in 0..BLOCK {
            let f = r as f32 * scale;
            let (left, right) = (lerp(c[0], c[2], f), lerp(c[1], c[3], f));
            let step = V3::new((right.x - left.x) * scale, (right.y - left.y) * scale, (right.z - left.z) * scale);
            let seen = trace::trace(&self.prims, prims, &self.ground, features, edge, o, &Rays::along(left, step));
            let row = &mut self.band[(r0 + r) * 2 * w + 2 * x0..(r0 + r) * 2 * w + 2 * x1];
            let materials = seen.materials();
            for (p, pair) in row.chunks_exact_mut(4).zip(materials.chunks_exact(2)) {
                p.copy_from_slice(
                    &self.pairs[(usize::from(pair[0]) * MATERIALS + usize::from(pair[1])) % (MATERIALS * MATERIALS)],
                );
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
            let drawn = &self.drawn[(r / BLOCK) * self.blocks_x..(r / BLOCK + 1) * self.blocks_x];
            // A pair that differs from the pair before it (or whose two lumas differ) holds a
            // change of colour; its first pixel stands for it.
            let pair = |p: usize| u32::from_le_bytes([src[4 * p], src[4 * p + 1], src[4 * p + 2], src[4 * p + 3]]);
            let differs = |p: usize| pair(p) != pair(p - 1) || src[4 * p] != src[4 * p + 2];
            // The pixels to filter, as merged ranges.
            let mut pending: Option<(usize, usize)> = None;
            for bx in 0..self.blocks_x {
                let same_as_left = match (drawn[bx], bx.checked_sub(1).map(|a| drawn[a])) {
                    (Drawn::Uniform(m), Some(Drawn::Uniform(l))) => m == l,
                    (Drawn::Uniform(_), None) => true,
                    _ => false,
                };
                if same_as_left {
                    continue;
                }
                for p in (bx * BLOCK / 2).max(1)..((bx + 1) * BLOCK).min(w) / 2 {
                    if differs(p) {
                        let x = 2 * p;
                        let (lo, hi) = (x.saturating_sub(k + 1), (x + k + 2).min(w));
                        pending = match pending {
                            Some((a, b)) if lo <= b => Some((a, hi)),
                            Some((a, b)) => {
                                effects::box_filter(src, row, a, b, k);
                                Some((lo, hi))
                            }
                            None => Some((lo, hi)),
                        };
                    }
                }
            }
            if let Some((a, b)) = pending {
                effects::box_filter(src, row, a, b, k);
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
    let lens = camera.lens;
    let mut out = Vec::with_capacity(lens.width * lens.height);
    let mut rays = Vec::with_capacity(trace::LANES);
    for y in 0..lens.height {
        for x0 in (0..lens.width).step_by(trace::LANES) {
            rays.clear();
            for x in x0..(x0 + trace::LANES).min(lens.width) {
                let r = lens.unproject(Vector2::new(x as f64 + 0.5, y as f64 + 0.5));
                rays.push(rotate(&m, V3::new(r.x as f32, r.y as f32, r.z as f32)));
            }
            let seen = trace::trace(&prims, prims.all(), &ground, ground.all(), true, o, &Rays::of(&rays));
            out.extend(seen.materials()[..rays.len()].iter().map(|&b| trace::material(b)));
        }
    }
    out
}

/// The pixel of a field point seen by `camera` on a robot at `pose` (for tests).
pub fn project(pose: Pose, camera: &Camera, p: Vector3<f64>) -> Option<Vector2<f64>> {
    let robot = pose.to_robot(p.xy());
    camera.project(Vector3::new(robot.x, robot.y, p.z))
}
