//! Landmark poles, goals, goal posts and the free part of a goal.
//!
//! Poles: three goal-coloured regions stacked top to bottom (each next one starting at most
//! `pole_gap` rows below the previous one's bottom, sharing at least half the narrower one's
//! columns, widths within a factor of 2.5), outer, other, outer colour. The pole stands where the
//! lowest segment's bottom meets the ground; the confidence compares the pole's pixel height with
//! the camera model's for a 60 cm pole there.
//!
//! Goals: the goal-coloured regions not used by poles that overlap the largest one's rows and lie
//! within one goal width of it (a goalkeeper can split a goal in two), together at least
//! `min_goal_area` pixels. A post's foot is the lowest run of the goal in the outer tenth of its
//! box (at least 3 columns); a post whose side of the box touches the image edge, or with a
//! robot in front (black, cyan or magenta) in that tenth or the three columns beyond it just
//! above its foot, is not seen.
//! Confidence: 1 with both posts, 0.7 with one, 0.5 with none. The free area is scanned on the
//! image row of the point between the posts at [`FREE_SCAN_HEIGHT`] (without both posts: 30 %
//! of the way from the higher post foot up to the box's top): the widest stretch of goal colour
//! between the posts, gaps of up to `free_gap` pixels bridged.

use nalgebra::Vector2;

use super::{
    BBox, Detections, FreeArea, Goal, GoalColour, POLE_RADIUS, POLE_SEGMENT, POST_RADIUS, Pole, Post, Thresholds, Used,
    agreement, behind, ground, pixel,
};
use crate::camera::Camera;
use crate::colour::ColourClass;
use crate::segment::Segmenter;

/// How far a post's runs may step sideways from one row to the next while its foot is followed
/// down, pixels.
const POST_SLANT: u16 = 2;

/// Height above the ground at which the free part of a goal is measured, m.
pub const FREE_SCAN_HEIGHT: f64 = 0.2;

pub(super) fn poles(seg: &Segmenter, camera: &Camera, th: &Thresholds, out: &mut Detections, used: &mut Used) {
    for outer in [GoalColour::Yellow, GoalColour::Blue] {
        let (outer_regions, middle_regions) = (seg.listed(outer.class()), seg.listed(outer.other().class()));
        for &top in outer_regions {
            if used.iter().any(|&u| u == top) {
                continue;
            }
            let Some(middle) = below(seg, top, middle_regions, th) else { continue };
            let Some(bottom) = below(seg, middle, outer_regions, th).filter(|&b| b != top) else { continue };
            let bbox =
                BBox::of(seg.region(top)).union(BBox::of(seg.region(middle))).union(BBox::of(seg.region(bottom)));
            let (cx, _) = seg.region(bottom).centroid();
            let foot = pixel(cx, bbox.y1 as f64 + 1.0);
            let Some(surface) = ground(camera, foot, 0.0, th) else { continue };
            let pos = behind(camera, surface, POLE_RADIUS);
            let expected = camera
                .project_unclipped(nalgebra::Vector3::new(surface.x, surface.y, 3.0 * POLE_SEGMENT))
                .map_or(0.0, |top_px| foot.y - top_px.y);
            let conf = agreement(bbox.height() as f64, expected).max(0.05);
            if out.poles.push(Pole { outer, bbox, pos, conf }) {
                used.push(top);
                used.push(middle);
                used.push(bottom);
            }
        }
    }
}

/// The region of `candidates` stacked right below `upper`.
fn below(seg: &Segmenter, upper: u32, candidates: &[u32], th: &Thresholds) -> Option<u32> {
    let a = BBox::of(seg.region(upper));
    candidates.iter().copied().find(|&c| {
        let b = BBox::of(seg.region(c));
        let narrower = a.width().min(b.width());
        let ratio = a.width().max(b.width()) as f64 / narrower as f64;
        b.y0 > a.y0 && b.y0 + 2 >= a.y1 && b.y0 <= a.y1 + th.pole_gap && 2 * a.x_overlap(b) >= narrower && ratio <= 2.5
    })
}

pub(super) fn goal(seg: &Segmenter, camera: &Camera, th: &Thresholds, colour: GoalColour, used: &Used) -> Option<Goal> {
    let class = colour.class();
    let unused = |i: &&u32| !used.iter().any(|u| u == *i);
    let &largest = seg.listed(class).iter().find(unused)?;
    let core = BBox::of(seg.region(largest));
    let mut bbox = core;
    let mut area = 0;
    for &i in seg.listed(class).iter().filter(unused) {
        let b = BBox::of(seg.region(i));
        let rows_overlap = b.y0 <= core.y1 && core.y0 <= b.y1;
        let near = b.x0 <= core.x1 + core.width() && core.x0 <= b.x1 + core.width();
        if rows_overlap && near {
            bbox = bbox.union(b);
            area += seg.region(i).area;
        }
    }
    if area < th.min_goal_area {
        return None;
    }
    let band = (bbox.width() / 10).max(3);
    let last = seg.width() as u16 - 1;
    // `near`: the post's band and three columns beyond it, where a robot in front would hide
    // the post (the goal's edge is then the robot's, not the post's).
    let post_at = |x0: u16, x1: u16, near: (u16, u16)| {
        let foot = lowest_run(seg, class as u8, bbox, x0, x1)?;
        let hidden = (0..3).any(|dy| {
            let y = (foot.y as usize).saturating_sub(dy + 1);
            [ColourClass::Black, ColourClass::Cyan, ColourClass::Magenta]
                .into_iter()
                .any(|c| seg.row_has(y, near.0, near.1, c))
        });
        let surface = ground(camera, foot, 0.0, th).filter(|_| !hidden)?;
        Some(Post { pixel: foot, pos: behind(camera, surface, POST_RADIUS) })
    };
    let left = if bbox.x0 == 0 {
        None
    } else {
        post_at(bbox.x0, bbox.x0 + band - 1, (bbox.x0.saturating_sub(3), bbox.x0 + band - 1))
    };
    let inner = (bbox.x1 + 1).saturating_sub(band);
    let right = if bbox.x1 == last { None } else { post_at(inner, bbox.x1, (inner, bbox.x1 + 3)) };
    let centre = left.zip(right).map(|(l, r)| (l.pos + r.pos) / 2.0);
    let bearing = camera.bearing(pixel((bbox.x0 as f64 + bbox.x1 as f64 + 1.0) / 2.0, bbox.y1 as f64));
    let conf = match (left.is_some(), right.is_some()) {
        (true, true) => 1.0,
        (false, false) => 0.5,
        _ => 0.7,
    };
    let free = free_area(seg, camera, class as u8, bbox, left, right, th);
    Some(Goal { colour, bbox, left, right, centre, bearing, free, conf })
}

/// The foot (bottom centre) of a post: the lowest run of `class` inside `bbox` that overlaps
/// columns `x0..=x1`, followed down through the runs below it that overlap it (within
/// [`POST_SLANT`] pixels), because the fisheye slants posts near the image's sides: the foot of
/// a post seen 60° off the axis lies 15 pixels inward of its top, outside the band the search
/// starts in, and the band's lowest run is then the post's middle (4.2 m read as 6.3 m).
fn lowest_run(seg: &Segmenter, class: u8, bbox: BBox, x0: u16, x1: u16) -> Option<Vector2<f64>> {
    let (mut y, mut span) = (bbox.y0..=bbox.y1).rev().find_map(|y| {
        let (runs, _) = seg.row(y as usize);
        let r = runs.iter().find(|r| r.class == class && r.x0 <= x1 && x0 < r.x1)?;
        Some((y, (r.x0.max(x0), r.x1.min(x1 + 1))))
    })?;
    while (y as usize) + 1 < seg.height() {
        let (runs, _) = seg.row(y as usize + 1);
        let (lo, hi) = (span.0.saturating_sub(POST_SLANT), span.1.saturating_add(POST_SLANT));
        let Some(r) = runs.iter().find(|r| r.class == class && r.x0 < hi && lo < r.x1) else { break };
        // Only the part of the run beside the span above: a goal's bottom bar or side wall
        // joining the post must not pull its foot sideways.
        span = (r.x0.max(lo), r.x1.min(hi));
        y += 1;
    }
    Some(pixel((span.0 as f64 + span.1 as f64) / 2.0, y as f64 + 1.0))
}

fn free_area(
    seg: &Segmenter,
    camera: &Camera,
    class: u8,
    bbox: BBox,
    left: Option<Post>,
    right: Option<Post>,
    th: &Thresholds,
) -> Option<FreeArea> {
    // The row through the goal mouth at FREE_SCAN_HEIGHT (a shot's height, below any keeper's
    // head), from the posts when both are known, else 30 % up from the higher foot.
    let higher_foot = [left, right].iter().flatten().map(|p| p.pixel.y).fold(bbox.y1 as f64 + 1.0, f64::min);
    let fallback = higher_foot - 0.3 * (higher_foot - bbox.y0 as f64);
    let mouth = left.zip(right).and_then(|(l, r)| {
        let mid = (l.pos + r.pos) / 2.0;
        camera.project_unclipped(nalgebra::Vector3::new(mid.x, mid.y, FREE_SCAN_HEIGHT)).map(|px| px.y)
    });
    let row = mouth.unwrap_or(fallback).clamp(bbox.y0 as f64, bbox.y1 as f64) as u16;
    let (from, to) = (
        left.map_or(bbox.x0, |p| p.pixel.x as u16),
        right.map_or(bbox.x1 + 1, |p| (p.pixel.x as u16).max(bbox.x0 + 1)),
    );
    let (runs, _) = seg.row(row as usize);
    // Column spans [start, end).
    let mut best: Option<(u16, u16)> = None;
    let mut current: Option<(u16, u16)> = None;
    for r in runs.iter().filter(|r| r.class == class && r.x1 > from && r.x0 < to) {
        let (a, b) = (r.x0.max(from), r.x1.min(to));
        current = match current {
            Some((s, e)) if a <= e + th.free_gap => Some((s, b)),
            _ => Some((a, b)),
        };
        if let Some((s, e)) = current
            && best.is_none_or(|(bs, be)| e - s > be - bs)
        {
            best = Some((s, e));
        }
    }
    let (x0, x1) = best?;
    let y = row as f64 + 0.5;
    Some(FreeArea {
        row,
        x0,
        x1,
        left: camera.bearing(pixel(x0 as f64, y)),
        right: camera.bearing(pixel(x1 as f64, y)),
        centre: camera.bearing(pixel((x0 as f64 + x1 as f64) / 2.0, y)),
        fraction: (x1 - x0) as f64 / to.saturating_sub(from).max(1) as f64,
    })
}
