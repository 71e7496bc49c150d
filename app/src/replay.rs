//! Replays people can watch: a game as a self-contained HTML file (no network access needed)
//! that animates the field from the top: robots (discs of their true radius) with heading,
//! number and role, the ball (its true radius), the goals (filled in their yellow or blue, their
//! outline in the colour of the team that defends them, so it follows the side switch), the
//! score, the game clock (the half and the playing time left in it, as the GameController
//! shows it) and the game state, with play, pause, seek and speed.
//!
//! Guarantees: the file contains everything (data as JSON, drawing code); the output is
//! deterministic (same replay, same bytes); text from the replay cannot break out of the page
//! (`<` is escaped inside the data).

use serde::Serialize;

/// Field geometry in metres (the lines drawn).
#[derive(Clone, Debug, Serialize)]
pub struct Field {
    pub length: f64,
    pub width: f64,
    pub goal_width: f64,
    pub goal_depth: f64,
    pub penalty_mark: f64,
    pub center_circle_diameter: f64,
    pub goal_area_length: f64,
    pub goal_area_width: f64,
    pub border: f64,
    /// Radius of a robot's footprint disc, m (`robot.radius`).
    pub robot_radius: f64,
    pub ball_radius: f64,
    /// The yellow goal is the one at −x (the other one is blue).
    pub yellow_negative_x: bool,
}

impl Field {
    /// RoboCup Humanoid KidSize.
    pub fn kid_size() -> Self {
        Self {
            length: 9.0,
            width: 6.0,
            goal_width: 2.6,
            goal_depth: 0.6,
            penalty_mark: 1.5,
            center_circle_diameter: 1.5,
            goal_area_length: 1.0,
            goal_area_width: 3.0,
            border: 1.0,
            robot_radius: 0.12,
            ball_radius: 0.075,
            yellow_negative_x: true,
        }
    }
}

/// One robot in one frame.
#[derive(Clone, Debug, Serialize)]
pub struct RobotFrame {
    /// 0 home, 1 away.
    pub team: u8,
    pub number: u8,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    /// A short role name shown next to the robot (`striker`, `goalie`, ...).
    pub role: String,
    pub fallen: bool,
}

/// The world at one instant.
#[derive(Clone, Debug, Serialize)]
pub struct Frame {
    /// Simulated time in seconds (playback runs on it).
    pub t: f64,
    /// The half (1 or 2).
    pub half: u8,
    /// The game clock: playing time left in the half, s (it stands outside playing).
    pub clock: f64,
    pub ball: [f64; 2],
    pub robots: Vec<RobotFrame>,
    pub score: [u32; 2],
    /// Game state as the GameController names it (`PLAYING`, `SET`, ...).
    pub state: String,
    /// What happened since the previous frame (`goal home`, `fall away 2`, ...).
    pub events: Vec<String>,
    /// The home team defends the goal at −x (drawn on the left); teams switch sides at half time.
    pub home_left: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct Replay {
    pub title: String,
    pub teams: [String; 2],
    pub field: Field,
    pub frames: Vec<Frame>,
}

/// The replay as one HTML page.
pub fn html(replay: &Replay) -> String {
    // Serialising plain data cannot fail; an empty object keeps the page working if it did.
    let json = serde_json::to_string(replay).unwrap_or_else(|_| "{}".into());
    // Inside <script> only `</` can end the element early.
    let json = json.replace("</", "<\\/");
    let title = escape(&replay.title);
    let mut page = String::with_capacity(json.len() + PAGE.len() + 256);
    page.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>");
    page.push_str(&title);
    page.push_str("</title>\n<style>");
    page.push_str(STYLE);
    page.push_str("</style></head>\n<body>\n<script id=\"replay-data\" type=\"application/json\">");
    page.push_str(&json);
    page.push_str("</script>\n");
    page.push_str(PAGE);
    page.push_str("\n</body></html>\n");
    page
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

const STYLE: &str = "body{margin:0;background:#1b1b1b;color:#eee;font:14px system-ui,sans-serif}\
#top{display:flex;gap:16px;align-items:center;padding:8px 12px;background:#2a2a2a}\
#score{font-size:20px;font-weight:600}#clock{font-variant-numeric:tabular-nums}\
canvas{display:block;margin:0 auto;max-width:100%}#controls{display:flex;gap:10px;align-items:center;padding:8px 12px}\
#seek{flex:1}#events{padding:4px 12px;color:#bbb;height:3.2em;overflow:hidden}.home{color:#4da3ff}.away{color:#ff5c5c}";

const PAGE: &str = r###"<div id="top"><span id="score"></span><span id="state"></span><span id="clock"></span></div>
<canvas id="field" width="1100" height="800"></canvas>
<div id="controls"><button id="play">Play</button><input id="seek" type="range" min="0" value="0">
<label>speed <select id="speed"><option>0.5</option><option selected>1</option><option>2</option><option>4</option><option>8</option><option>16</option></select></label></div>
<div id="events"></div>
<script>
"use strict";
const R = JSON.parse(document.getElementById("replay-data").textContent);
const F = R.field, frames = R.frames || [];
const cv = document.getElementById("field"), g = cv.getContext("2d");
const W = F.length + 2 * F.border, H = F.width + 2 * F.border;
const scale = Math.min(cv.width / W, cv.height / H);
const px = x => (x + W / 2) * scale, py = y => (H / 2 - y) * scale;
const colors = ["#4da3ff", "#ff5c5c"];
function line(x1, y1, x2, y2) { g.beginPath(); g.moveTo(px(x1), py(y1)); g.lineTo(px(x2), py(y2)); g.stroke(); }
function rect(x1, y1, x2, y2) { g.strokeRect(px(x1), py(y2), (x2 - x1) * scale, (y2 - y1) * scale); }
function field(homeLeft) {
  g.fillStyle = "#2e7d32"; g.fillRect(0, 0, cv.width, cv.height);
  g.strokeStyle = "#fff"; g.lineWidth = Math.max(1, 0.05 * scale);
  const L = F.length / 2, Wd = F.width / 2;
  rect(-L, -Wd, L, Wd); line(0, -Wd, 0, Wd);
  g.beginPath(); g.arc(px(0), py(0), F.center_circle_diameter / 2 * scale, 0, 2 * Math.PI); g.stroke();
  for (const s of [-1, 1]) {
    rect(Math.min(s * L, s * (L - F.goal_area_length)), -F.goal_area_width / 2, Math.max(s * L, s * (L - F.goal_area_length)), F.goal_area_width / 2);
    g.fillStyle = "#fff"; g.fillRect(px(s * (L - F.penalty_mark)) - 3, py(0) - 3, 6, 6);
    // The goal in its own colour; its outline in the colour of the team defending it now.
    const x1 = Math.min(s * L, s * (L + F.goal_depth)), x2 = Math.max(s * L, s * (L + F.goal_depth));
    g.fillStyle = (s < 0) === F.yellow_negative_x ? "#fdd835" : "#1e88e5";
    g.fillRect(px(x1), py(F.goal_width / 2), (x2 - x1) * scale, F.goal_width * scale);
    const defender = (s < 0) === homeLeft ? 0 : 1;
    g.strokeStyle = colors[defender]; g.lineWidth = Math.max(2, 0.06 * scale);
    rect(x1, -F.goal_width / 2, x2, F.goal_width / 2);
    document.body.dataset[s < 0 ? "leftGoal" : "rightGoal"] = String(defender);
    g.strokeStyle = "#fff"; g.lineWidth = Math.max(1, 0.05 * scale);
  }
}
function robot(r) {
  const x = px(r.x), y = py(r.y), rad = F.robot_radius * scale;
  document.body.dataset.robotRadius = rad.toFixed(1);
  g.fillStyle = r.fallen ? "#777" : colors[r.team]; g.strokeStyle = r.fallen ? colors[r.team] : "#111"; g.lineWidth = r.fallen ? 4 : 2;
  g.beginPath(); g.arc(x, y, rad, 0, 2 * Math.PI); g.fill(); g.stroke();
  g.strokeStyle = "#fff"; g.beginPath(); g.moveTo(x, y); g.lineTo(x + Math.cos(r.theta) * rad * 1.6, y - Math.sin(r.theta) * rad * 1.6); g.stroke();
  g.fillStyle = "#fff"; g.font = "bold " + Math.max(9, Math.round(rad * 1.2)) + "px sans-serif"; g.textAlign = "center"; g.textBaseline = "middle";
  g.fillText(String(r.number), x, y);
  g.font = Math.max(9, Math.round(rad * 0.9)) + "px sans-serif"; g.fillText(r.role + (r.fallen ? " (down)" : ""), x, y + rad * 1.9);
}
let index = 0, playing = false, speed = 1, last = null, acc = 0;
const seek = document.getElementById("seek");
seek.max = Math.max(0, frames.length - 1);
function gameClock(f) { const s = Math.ceil(f.clock); return (f.half === 2 ? "2nd" : "1st") + " half " + Math.floor(s / 60) + ":" + String(s % 60).padStart(2, "0"); }
function draw() {
  const f = frames[index];
  field(f ? f.home_left : true);
  if (f) {
    f.robots.forEach(robot);
    g.fillStyle = "#ff9800"; g.strokeStyle = "#111"; g.lineWidth = 1; g.beginPath(); g.arc(px(f.ball[0]), py(f.ball[1]), Math.max(2, F.ball_radius * scale), 0, 2 * Math.PI); g.fill(); g.stroke();
    // The team that defends the left goal is named on the left (sides switch at half time).
    const L = f.home_left ? 0 : 1, cls = ["home", "away"];
    document.getElementById("score").innerHTML = '<span class="' + cls[L] + '"></span> ' + f.score[L] + " : " + f.score[1 - L] + ' <span class="' + cls[1 - L] + '"></span>';
    document.querySelector("#score ." + cls[L]).textContent = R.teams[L];
    document.querySelector("#score ." + cls[1 - L]).textContent = R.teams[1 - L];
    document.getElementById("state").textContent = f.state;
    document.getElementById("clock").textContent = gameClock(f);
    if (f.events.length) document.getElementById("events").textContent = gameClock(f) + "  " + f.events.join(", ");
  }
  seek.value = index;
  document.body.dataset.frame = String(index);
  document.body.dataset.drawn = "1";
}
function tick(now) {
  if (!playing) { last = null; return; }
  if (last !== null && frames.length > 1) {
    acc += (now - last) / 1000 * speed;
    while (index < frames.length - 1 && frames[index + 1].t - frames[index].t <= acc) { acc -= frames[index + 1].t - frames[index].t; index++; }
    if (index >= frames.length - 1) { playing = false; document.getElementById("play").textContent = "Play"; }
    draw();
  }
  last = now;
  requestAnimationFrame(tick);
}
document.getElementById("play").onclick = () => {
  playing = !playing; document.getElementById("play").textContent = playing ? "Pause" : "Play";
  if (playing) { if (index >= frames.length - 1) index = 0; acc = 0; requestAnimationFrame(tick); }
};
seek.oninput = () => { index = Number(seek.value); acc = 0; draw(); };
document.getElementById("speed").onchange = e => { speed = Number(e.target.value); };
document.addEventListener("keydown", e => { if (e.key === " ") { e.preventDefault(); document.getElementById("play").click(); } });
draw();
document.title = document.title + " (" + frames.length + " frames)";
</script>"###;

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Replay {
        let frames = (0..50)
            .map(|i| {
                let t = i as f64 * 0.048;
                Frame {
                    t,
                    ball: [t * 0.5, 0.2],
                    robots: vec![
                        RobotFrame {
                            team: 0,
                            number: 1,
                            x: -1.0 + t,
                            y: 0.0,
                            theta: 0.0,
                            role: "striker".into(),
                            fallen: false,
                        },
                        RobotFrame {
                            team: 1,
                            number: 1,
                            x: 4.0,
                            y: 0.0,
                            theta: 3.0,
                            role: "goalie".into(),
                            fallen: i > 40,
                        },
                    ],
                    score: [u32::from(i > 30), 0],
                    state: "PLAYING".into(),
                    events: if i == 31 { vec!["goal home".into()] } else { Vec::new() },
                    home_left: true,
                    half: 1,
                    clock: 600.0 - t,
                }
            })
            .collect();
        Replay {
            title: "chaser vs chaser </script><b>".into(),
            teams: ["home".into(), "away".into()],
            field: Field::kid_size(),
            frames,
        }
    }

    #[test]
    fn page_is_self_contained_and_escaped() {
        let page = html(&sample());
        assert!(page.starts_with("<!DOCTYPE html>"));
        assert!(!page.contains("http://") && !page.contains("https://"), "no network access needed");
        assert_eq!(page.matches("</script>").count(), 2, "the title and data cannot close a script early");
        assert!(page.contains("&lt;/script&gt;&lt;b&gt;"));
        assert_eq!(html(&sample()), page, "deterministic");
    }
}
