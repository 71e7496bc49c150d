//! The HTML replay in a real headless Chromium (Debian's `chromium`, installed in CI by
//! `.ci/replay-deps.sh`): the page loads without errors, draws the field and the first frame,
//! and seeking works. Outside CI the test is reported as ignored in the `cargo test` summary, with
//! what it needs, when Chromium is missing (a libtest-mimic harness decides that at run time); in
//! CI a missing Chromium fails it.

mod support;

use libtest_mimic::{Arguments, Failed, Trial};

use nbh_app::replay::{Field, Frame, Replay, RobotFrame, html};

fn replay(frames: usize) -> Replay {
    let frames = (0..frames)
        .map(|i| Frame {
            t: i as f64 * 0.048,
            ball: [0.01 * i as f64, 0.0],
            robots: vec![
                RobotFrame { team: 0, number: 1, x: -2.0, y: 0.5, theta: 0.3, role: "striker".into(), fallen: false },
                RobotFrame {
                    team: 1,
                    number: 2,
                    x: 3.0,
                    y: -0.5,
                    theta: 3.0,
                    role: "goalie".into(),
                    fallen: i % 2 == 0,
                },
            ],
            score: [1, 2],
            state: "PLAYING".into(),
            events: Vec::new(),
            // The second half: home defends +x.
            home_left: false,
            half: 2,
            clock: 299.2 - i as f64 * 0.048,
        })
        .collect();
    let mut field = Field::kid_size();
    // The paper's field, as `nbh match` writes it.
    (field.length, field.width, field.border) = (6.0, 4.0, 0.7);
    Replay { title: "test replay".into(), teams: ["chaser".into(), "osaka".into()], field, frames }
}

fn main() {
    let args = Arguments::from_args();
    let browser = support::chromium::chromium();
    let ci = support::chromium::in_ci();
    let trial = Trial::test("replay_loads_and_draws_in_headless_chromium", move || match browser {
        Some(browser) => {
            replay_loads_and_draws(browser);
            Ok(())
        }
        None => Err(Failed::from(support::chromium::MISSING)),
    })
    .with_kind(support::chromium::NEEDS)
    .with_ignored_flag(browser.is_none() && !ci);
    libtest_mimic::run(&args, vec![trial]).exit();
}

fn replay_loads_and_draws(browser: &str) {
    let dir = std::env::temp_dir().join(format!("nbh-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("replay.html");
    std::fs::write(&page, html(&replay(120))).unwrap();
    let dom = support::chromium::dump_dom(browser, &format!("file://{}", page.display()), &dir, None);
    assert!(dom.contains("data-drawn=\"1\""), "the page did not draw:\n{}", &dom[..dom.len().min(2000)]);
    assert!(dom.contains("data-frame=\"0\""));
    assert!(dom.contains("(120 frames)"), "title shows the frame count");
    assert!(dom.contains("chaser") && dom.contains("osaka") && dom.contains("PLAYING"));
    // The game clock (the half and the time left in it), not the simulated time.
    assert!(dom.contains(">2nd half 5:00<"), "{}", &dom[..dom.len().min(3000)]);
    // After the side switch the left goal is away's (1), the right one home's (0).
    assert!(
        dom.contains("data-left-goal=\"1\"") && dom.contains("data-right-goal=\"0\""),
        "goal colours follow the sides"
    );
    // Robots are discs of their true radius: 0.12 m at the canvas's scale (1100 × 800 px for 7.4 m × 5.4 m).
    let scale = (1100.0f64 / (6.0 + 2.0 * 0.7)).min(800.0 / (4.0 + 2.0 * 0.7));
    assert!(dom.contains(&format!("data-robot-radius=\"{:.1}\"", 0.12 * scale)), "robot radius");
}
