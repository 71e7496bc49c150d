//! The live monitor (`nbh match --monitor`) in a real headless Chromium: a short match is
//! recorded into a monitor, then the page is loaded from the monitor's server and must show
//! every behavior of a robot's soccer layer with the activation the server reports, and mark as
//! in effect exactly the inhibition edges whose two desired activations are above zero. Reported
//! as ignored, with what it needs, when Chromium is missing outside CI.

mod support;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};

use libtest_mimic::{Arguments, Failed, Trial};
use nbh_app::game::{BusMode, MatchOptions, TeamName, VisionMode, play};
use nbh_app::monitor::match_monitor;
use nbh_runtime::trace::{ColumnKind, LayoutLayer, TraceColumn, TraceLayout, TraceRecorder, TraceSink, TraceStream};

fn main() {
    let args = Arguments::from_args();
    let browser = support::chromium::chromium();
    let trial = |name: &'static str, test: fn(&str)| {
        Trial::test(name, move || match browser {
            Some(browser) => {
                test(browser);
                Ok(())
            }
            None => Err(Failed::from(support::chromium::MISSING)),
        })
        .with_kind(support::chromium::NEEDS)
        .with_ignored_flag(browser.is_none() && !support::chromium::in_ci())
    };
    let trials = vec![
        trial("monitor_shows_a_match_as_the_server_has_it", monitor_shows_a_match),
        trial("monitor_marks_exactly_the_edges_in_effect", monitor_marks_the_edges_in_effect),
        Trial::test("match_monitor_on_an_address_in_use_is_refused_before_the_match", refused_address),
    ];
    libtest_mimic::run(&args, trials).exit();
}

fn refused_address() -> Result<(), Failed> {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["match", "--half-minutes", "0.1", "--monitor", &addr])
        .output()
        .unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(2), "{stdout}{stderr}");
    assert!(stderr.contains(&format!("cannot listen on {addr}")) && stderr.contains("another port"), "{stderr}");
    assert!(!stdout.contains("result:"), "no match is played: {stdout}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nbh"))
        .args(["match", "--monitor", "localhost"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--monitor"));
    Ok(())
}

fn get(addr: SocketAddr, path: &str) -> serde_json::Value {
    let mut s = TcpStream::connect(addr).expect("connect");
    write!(s, "GET {path} HTTP/1.1\r\nHost: test\r\n\r\n").expect("send");
    let mut text = String::new();
    s.read_to_string(&mut text).expect("answer");
    let body = text.split_once("\r\n\r\n").expect("head and body").1;
    serde_json::from_str(body).expect("JSON")
}

/// The value of attribute `name` in the start tag that begins at `tag`.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let tag = &tag[..tag.find('>')?];
    let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    Some(&tag[at..at + tag[at..].find('"')?])
}

fn monitor_shows_a_match(browser: &str) {
    let nimbro = TeamName::parse("nimbro").unwrap();
    let chaser = TeamName::parse("chaser").unwrap();
    let (monitor, sink) = match_monitor("127.0.0.1:0".parse().unwrap(), nimbro, chaser, 1).expect("monitor");
    let stream = TraceStream::with_slab_ticks(sink, 4).unwrap();
    let options = MatchOptions {
        players: 1,
        solo: [false; 2],
        seed: 3,
        half_minutes: Some(0.1),
        replay_every: 0,
        verbose: false,
        realtime: false,
        record: Some(stream.tap()),
        bus: BusMode::Direct,
        vision: VisionMode::default(),
    };
    let outcome = play(&nbh_sim::SimConfig::kid_size(), nimbro, chaser, &options).expect("match");
    stream.finish(outcome.traces.expect("recorded").recorders).expect("finish");

    // What the server says about the home robot's soccer layer.
    let structure = get(monitor.local_addr(), "/structure");
    let live = get(monitor.local_addr(), "/live");
    assert_eq!(live["finished"], true);
    let tables = structure["tables"].as_array().unwrap();
    let (t, table) =
        tables.iter().enumerate().find(|(_, t)| t["layers"][0]["path"] == "home1/team/tactics").expect("home1");
    let layers = table["layers"].as_array().unwrap();
    let (l, layer) = layers.iter().enumerate().find(|(_, l)| l["path"] == "home1/team/player/soccer").expect("soccer");
    let values = live["tables"][t][l]["values"].as_array().unwrap();
    let column = |name: &str, kind: &str| {
        layer["columns"].as_array().unwrap().iter().position(|c| c["name"] == name && c["kind"] == kind).unwrap()
    };
    let graph = table["graph"].as_array().unwrap().iter().find(|g| g["path"] == "team/player/soccer").expect("graph");
    let behaviors: Vec<&str> = graph["behaviors"].as_array().unwrap().iter().map(|b| b.as_str().unwrap()).collect();
    let desired: Vec<f64> =
        behaviors.iter().map(|b| values[column(&format!("desired.{b}"), "desired")].as_f64().unwrap_or(0.0)).collect();
    let mut in_effect = 0;
    for chain in graph["chains"].as_array().unwrap() {
        let c: Vec<usize> = chain.as_array().unwrap().iter().map(|i| i.as_u64().unwrap() as usize).collect();
        for (a, &k) in c.iter().enumerate() {
            in_effect += c[a + 1..].iter().filter(|&&j| desired[k] > 1e-6 && desired[j] > 1e-6).count();
        }
    }
    for g in graph["groups"].as_array().unwrap() {
        for k in g["inhibitors"].as_array().unwrap() {
            for j in g["targets"].as_array().unwrap() {
                let (k, j) = (k.as_u64().unwrap() as usize, j.as_u64().unwrap() as usize);
                in_effect += usize::from(desired[k] > 1e-6 && desired[j] > 1e-6);
            }
        }
    }

    let dir = std::env::temp_dir().join(format!("nbh-monitor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dom = support::chromium::dump_dom(browser, &monitor.url(), &dir, Some(3000));
    assert!(dom.contains("run finished"), "status: {}", &dom[..dom.len().min(3000)]);
    let start = dom.find("data-layer=\"home1/team/player/soccer\"").expect("the soccer layer's card");
    let card = &dom[start..start + dom[start..].find("<section").unwrap_or(dom.len() - start)];
    for name in &behaviors {
        let at = card.find(&format!("data-behavior=\"{name}\"")).unwrap_or_else(|| panic!("no row for {name}"));
        let tag = &card[card[..at].rfind('<').unwrap()..];
        let shown: f64 = attribute(tag, "data-alpha").expect("data-alpha").parse().expect("a number");
        let served = values[column(name, "activation")].as_f64().unwrap();
        assert_eq!(shown, served, "{name}: the page shows α {shown}, the server has {served}");
    }
    assert_eq!(card.matches("data-effect=\"1\"").count(), in_effect, "edges in effect");
    let edges = card.matches("data-edge=").count();
    assert!(edges >= 9 * 8 / 2, "the chain of nine is expanded: {edges} edges");
    assert!(monitor.served() >= 4);
    let _ = std::fs::remove_dir_all(&dir);
}

/// nimbro's soccer layer with chosen desired activations: only edges whose inhibitor and target
/// both want to act are in effect.
fn monitor_marks_the_edges_in_effect(browser: &str) {
    let nimbro = TeamName::parse("nimbro").unwrap();
    let (monitor, mut sink) = match_monitor("127.0.0.1:0".parse().unwrap(), nimbro, nimbro, 1).expect("monitor");
    let team = nbh_behaviors::TEAMS.iter().find(|t| t.name == "nimbro").unwrap();
    let layout = TraceLayout::from_schema((team.new)().schema()).under("home1");
    let mut recorder = TraceRecorder::with_layout(layout.clone(), 4).unwrap();
    let soccer = layout.layers.iter().position(|l| l.path == "home1/team/player/soccer").expect("soccer");
    // The soccer layer's chain (`priority` from Ready and Wait down to SearchBall; SearchBall and
    // Wait inhibit GazeControl): GetUp, WalkToBall and GazeControl want to act, nobody else.
    let desired = |behavior: &str| match behavior {
        "GetUp" => 1.0,
        "WalkToBall" => 0.5,
        "GazeControl" => 0.7,
        _ => 0.0,
    };
    for (l, layer) in layout.layers.iter().enumerate() {
        let row = recorder.row(l, 0);
        for (value, column) in row.iter_mut().zip(&layer.columns) {
            *value = match column.name.strip_prefix("desired.") {
                Some(name) if l == soccer => desired(name),
                _ => 0.0,
            };
        }
    }
    assert!(layout.layers[soccer].columns.iter().any(|c| c.name == "desired.WalkToBall"), "nimbro's soccer layer");
    let world = TraceLayout {
        program: "world".into(),
        base_period_us: 12_000,
        layers: vec![LayoutLayer {
            path: "world".into(),
            period_ticks: 1,
            columns: vec![TraceColumn { name: "ball.x".into(), kind: ColumnKind::Sensor }],
        }],
    };
    sink.add_table(&TraceRecorder::with_layout(world, 4).unwrap()).unwrap();
    sink.add_table(&recorder).unwrap();
    sink.write_rows(1, &recorder).unwrap();
    let dir = std::env::temp_dir().join(format!("nbh-monitor-edges-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dom = support::chromium::dump_dom(browser, &monitor.url(), &dir, Some(3000));
    let start = dom.find("data-layer=\"home1/team/player/soccer\"").expect("the soccer layer's card");
    let card = &dom[start..start + dom[start..].find("<section").unwrap_or(dom.len() - start)];
    // GetUp ⊣ WalkToBall is the one edge in effect; GetUp's other targets and the edges into
    // GazeControl have a resting side.
    assert_eq!(card.matches("data-effect=\"1\"").count(), 1, "{card}");
    let edge = card.find("data-edge=\"GetUp&gt;WalkToBall\"").expect("the edge GetUp ⊣ WalkToBall");
    assert_eq!(attribute(&card[card[..edge].rfind('<').unwrap()..], "data-effect"), Some("1"));
    let _ = std::fs::remove_dir_all(&dir);
}
