//! The text `nbh tournament` (and `nbh tournament merge`) prints: results, per-goal statistics,
//! the referee's stalled time, and with `--paired` the second team's results and the paired
//! difference per seed.
//!
//! Guarantees: a pure function of the setup and the game lines (sorted by index), so the shards'
//! merged lines print exactly what one run prints; no division by zero reaches the text (empty
//! sets print `n/a`).

use nbh_app::game::GoalRecord;

use super::{GameLine, GameResult, Setup, t95};

/// A goal scored this soon after a kick-off counts as "soon after a kick-off", s.
pub(crate) const SOON_AFTER_KICK_OFF: f64 = 30.0;
/// Shots from farther than this count as long shots, m.
pub(crate) const LONG_SHOT: f64 = 2.0;

/// Mean and half width of the 95 % confidence interval (Student's t).
fn mean_ci(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, t95(values.len().saturating_sub(1)) * (var / n).sqrt())
}

/// Team A's goal difference in one game.
fn difference(result: &GameResult, a_home: bool) -> f64 {
    let (ia, ib) = if a_home { (0, 1) } else { (1, 0) };
    f64::from(result.score[ia]) - f64::from(result.score[ib])
}

/// The statistics of `games` (sorted by index), as one run prints them.
pub(crate) fn report(setup: &Setup, games: &[GameLine]) -> String {
    let a_games: Vec<(&GameResult, bool)> = games.iter().map(|g| (&g.result, g.a_home)).collect();
    let mut lines = results(setup, &setup.home, &a_games);
    if let Some(p) = &setup.paired {
        let p_games: Vec<(&GameResult, bool)> =
            games.iter().filter_map(|g| g.paired.as_ref().map(|r| (r, g.a_home))).collect();
        lines.push(format!("paired: {p} vs {} on the same seeds and sides", setup.away));
        lines.extend(results(setup, p, &p_games).into_iter().skip(1).map(|l| format!("  {l}")));
        let diffs: Vec<f64> = games
            .iter()
            .filter_map(|g| g.paired.as_ref().map(|r| difference(&g.result, g.a_home) - difference(r, g.a_home)))
            .collect();
        let (mean, half) = mean_ci(&diffs);
        lines.push(format!(
            "paired difference ({} − {p}) of the goal difference per seed: mean {mean:+.2}, 95% CI [{:+.2}, {:+.2}]",
            setup.home,
            mean - half,
            mean + half
        ));
    }
    lines.iter().map(|line| format!("{line}\n")).collect()
}

/// The lines of `a` (team A or the paired team) against `setup.away` over `games`.
fn results(setup: &Setup, a: &str, games: &[(&GameResult, bool)]) -> Vec<String> {
    let (mut wins, mut draws, mut losses) = (0, 0, 0);
    let (mut goals_a, mut goals_b) = (0u64, 0u64);
    let mut diffs = Vec::new();
    let (mut poss_a, mut poss_all) = (0u64, 0u64);
    let (mut falls_a, mut falls_b) = (0u64, 0u64);
    let (mut touch_a, mut touch_b) = (Vec::new(), Vec::new());
    let (mut goals_of_a, mut goals_of_b) = (Vec::new(), Vec::new());
    let (mut stalled, mut drops) = (0.0, 0u64);
    let (mut disallowed_a, mut disallowed_b) = (0u64, 0u64);
    // Home minus away goals, whoever plays home: shows a side bias (e.g. in same-team runs).
    let mut home_minus_away = 0i64;
    for &(g, a_home) in games {
        home_minus_away += i64::from(g.score[0]) - i64::from(g.score[1]);
        let (ia, ib) = if a_home { (0, 1) } else { (1, 0) };
        let (ga, gb) = (g.score[ia], g.score[ib]);
        goals_a += u64::from(ga);
        goals_b += u64::from(gb);
        diffs.push(difference(g, a_home));
        match ga.cmp(&gb) {
            std::cmp::Ordering::Greater => wins += 1,
            std::cmp::Ordering::Equal => draws += 1,
            std::cmp::Ordering::Less => losses += 1,
        }
        poss_a += g.possession[ia];
        poss_all += g.possession[0] + g.possession[1];
        falls_a += u64::from(g.falls[ia]);
        falls_b += u64::from(g.falls[ib]);
        touch_a.extend(g.first_touch[ia]);
        touch_b.extend(g.first_touch[ib]);
        for goal in &g.goals {
            if usize::from(goal.team) == ia { goals_of_a.push(*goal) } else { goals_of_b.push(*goal) }
        }
        stalled += g.stalled_seconds;
        drops += u64::from(g.drop_balls);
        disallowed_a += u64::from(g.disallowed[ia]);
        disallowed_b += u64::from(g.disallowed[ib]);
    }
    let n = diffs.len() as f64;
    let (mean, half) = mean_ci(&diffs);
    let avg = |v: &[f64]| if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
    let b = &setup.away;
    let possession = if poss_all == 0 { 0.0 } else { 100.0 * poss_a as f64 / poss_all as f64 };
    let last_seed = setup.seed.wrapping_add((games.len() as u64).saturating_sub(1));
    let p = setup.players;
    let playing = 2.0 * setup.half_seconds;
    vec![
        format!("tournament: {a} vs {b}, {} games, {p} v {p}, seeds {}..{last_seed}", games.len(), setup.seed),
        format!("{a}: {wins} wins, {draws} draws, {losses} losses"),
        format!("goals: {a} {goals_a}, {b} {goals_b}"),
        format!("goal difference: mean {mean:+.2}, 95% CI [{:+.2}, {:+.2}]", mean - half, mean + half),
        format!("possession ({a} touched the ball last): {possession:.1} %"),
        format!("falls per game: {a} {:.2}, {b} {:.2}", falls_a as f64 / n, falls_b as f64 / n),
        format!("time to first touch: {a} {:.1} s, {b} {:.1} s", avg(&touch_a), avg(&touch_b)),
        format!("by side: home − away goals, mean {:+.2} per game", home_minus_away as f64 / n),
        goal_line(a, b, &goals_of_a),
        goal_line(b, a, &goals_of_b),
        format!(
            "referee: stalled {:.1} s per game ({:.1} % of the playing time), {:.2} drop balls per game; goals \
             disallowed (kick-off shot): {a} {disallowed_a}, {b} {disallowed_b}",
            stalled / n,
            100.0 * stalled / (n * playing),
            drops as f64 / n
        ),
    ]
}

/// Per-goal statistics of `team`'s goals (against `other`).
fn goal_line(team: &str, other: &str, goals: &[GoalRecord]) -> String {
    if goals.is_empty() {
        return format!("goals of {team}: none");
    }
    let n = goals.len() as f64;
    let shots: Vec<f64> = goals.iter().filter_map(|g| g.shot_distance).collect();
    let long = shots.iter().filter(|&&d| d > LONG_SHOT).count();
    let soon: Vec<&GoalRecord> = goals.iter().filter(|g| g.after_kick_off <= SOON_AFTER_KICK_OFF).collect();
    let own = soon.iter().filter(|g| g.own_kick_off).count();
    let mut after: Vec<f64> = goals.iter().map(|g| g.after_kick_off).collect();
    after.sort_by(f64::total_cmp);
    let median = if after.len() % 2 == 1 {
        after[after.len() / 2]
    } else {
        0.5 * (after[after.len() / 2 - 1] + after[after.len() / 2])
    };
    let shot = if shots.is_empty() {
        "shot distance n/a".to_string()
    } else {
        format!(
            "shot distance mean {:.2} m, {:.0} % from more than {LONG_SHOT} m",
            shots.iter().sum::<f64>() / shots.len() as f64,
            100.0 * long as f64 / shots.len() as f64
        )
    };
    format!(
        "goals of {team}: {shot}; {:.0} % within {SOON_AFTER_KICK_OFF} s of a kick-off ({own} after its own, {} after \
         {other}'s); median {median:.1} s after the kick-off",
        100.0 * soon.len() as f64 / n,
        soon.len() - own
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(team: u8, shot: f64, after: f64, own: bool) -> GoalRecord {
        GoalRecord { team, time: 100.0, shot_distance: Some(shot), after_kick_off: after, own_kick_off: own }
    }

    #[test]
    fn per_goal_statistics_count_long_shots_and_goals_soon_after_a_kick_off() {
        let goals = [goal(0, 3.5, 18.0, false), goal(0, 1.0, 50.0, true), goal(0, 2.5, 10.0, true)];
        assert_eq!(
            goal_line("a", "b", &goals),
            "goals of a: shot distance mean 2.33 m, 67 % from more than 2 m; 67 % within 30 s of a kick-off (1 after \
             its own, 1 after b's); median 18.0 s after the kick-off"
        );
        assert_eq!(goal_line("a", "b", &[]), "goals of a: none");
    }

    #[test]
    fn the_paired_difference_is_per_seed() {
        let result = |score: [u32; 2]| GameResult {
            score,
            possession: [0, 0],
            falls: [0, 0],
            first_touch: [None, None],
            stalled_seconds: 30.0,
            drop_balls: 0,
            disallowed: [0, 0],
            goals: Vec::new(),
        };
        let setup = Setup {
            home: "a".into(),
            away: "b".into(),
            games: 2,
            seed: 1,
            players: 2,
            half_minutes: None,
            bus: "direct".into(),
            half_seconds: 600.0,
            config: String::new(),
            paired: Some("a:solo".into()),
        };
        // Game 0: a home wins 3:1 (+2), the variant 1:1 (0); game 1: a away 0:2 (+2), the variant 1:0 (−1).
        let line = |game: usize, a: [u32; 2], p: [u32; 2]| GameLine {
            format: String::new(),
            setup: setup.clone(),
            game,
            seed: 1 + game as u64,
            a_home: game == 0,
            result: result(a),
            paired: Some(result(p)),
        };
        let text = report(&setup, &[line(0, [3, 1], [1, 1]), line(1, [0, 2], [1, 0])]);
        let last = text.lines().last().unwrap();
        // Differences +2 and +3: mean +2.5, s = 0.707, t(1) = 12.706, half width 6.35.
        assert_eq!(
            last,
            "paired difference (a − a:solo) of the goal difference per seed: mean +2.50, 95% CI [-3.85, +8.85]"
        );
        assert!(
            text.contains("paired: a:solo vs b on the same seeds and sides\n  a:solo: 0 wins, 1 draws, 1 losses\n"),
            "{text}"
        );
        assert!(text.contains("referee: stalled 30.0 s per game (2.5 % of the playing time)"), "{text}");
    }
}
