//! The same flag means the same thing everywhere: the whole command tree is walked through
//! `--help`, and every long flag (and visible alias) that two commands share, or that the table
//! below names, must say its one meaning in its help line. A flag name that comes back with a
//! second meaning fails here, and so does a new shared flag nobody put in the table.
//!
//! Older spellings are kept as aliases so scripts keep working: visible ones (`--agents` for
//! `--robots`, `--jsonl` for `--log`, `--out` for `--output`, `--duration` for `--seconds`) are
//! checked like the names they stand for; hidden ones (`bt … --nodes` for `--node-models`,
//! `bt bench --pairs` for `--rounds`, `plan sample --planner` for `--algo`) exist only so old
//! command lines still parse, and are tested as such below.

use super::{ferrobot, json};
use std::collections::BTreeMap;

/// Each flag's one meaning: a phrase its help line contains (compared without case).
const MEANINGS: &[(&str, &str)] = &[
    ("agents", "Robots"),
    ("algo", "Algorithm"),
    ("alias", "Extra ID for a node"),
    ("beams", "LiDAR beams"),
    ("catalogue", "The catalogue"),
    ("cells", "Cells"),
    ("connect", "Zenoh endpoint"),
    ("detector", "`ground_truth`"),
    ("domain", "ROS domain id"),
    ("duration", "Seconds"),
    ("gif", "animated GIF"),
    ("handover", "the slot driver takes over"),
    ("policy-file", "learned policy"),
    ("instructions", "Instruction"),
    ("json", "Print one JSON object"),
    ("kill", "with SIGKILL"),
    ("jsonl", "as JSON lines to this file"),
    ("link-radius", "Link half-thickness (m)"),
    ("links", "Link lengths"),
    ("llm-url", "chat-completions endpoint"),
    ("listen", "listen on"),
    ("log", "as JSON lines to this file"),
    ("logs", "log"),
    ("map", "The map"),
    ("max-acc", "Acceleration limit"),
    ("format", "or json"),
    ("foxglove", "the Foxglove WebSocket protocol"),
    ("model", "model name"),
    ("node-models", "`<TreeNodesModel>` files"),
    ("nodes", "roadmap nodes"),
    ("noise", "noise"),
    ("obstacles", "JSON file"),
    ("ompl-log", "OMPL's benchmark log format"),
    ("out", "Output"),
    ("output", "Output"),
    ("pairs", "start/goal pairs"),
    ("planner", "`rules`"),
    ("png", "as a PNG"),
    ("problem", "The problem"),
    ("quick", "A small"),
    ("resolution", "Motion-check step"),
    ("robot", "The robot"),
    ("robots", "Robots"),
    ("rounds", "Timed rounds"),
    ("runs", "runs"),
    ("samples", "samples"),
    ("save", "write"),
    ("scen", "scen"),
    ("seconds", "Seconds"),
    ("record", "Record"),
    ("seed", "Seed"),
    ("shape", "line"),
    ("spacing", "Distance between neighbouring slots"),
    ("speak", "aloud with espeak-ng"),
    ("speed", "Simulated seconds per wall-clock second"),
    ("steps", "steps"),
    ("task", "plain-language task"),
    ("time-limit", "time limit"),
    ("timeout", "Give up waiting"),
    ("tip", "Tip link"),
    ("token", "Bearer token"),
    ("tree", "The tree to"),
    ("urdf", "URDF"),
    ("url", "Server URL"),
    ("world", "Scenario YAML"),
    ("worlds", "worlds"),
    ("zenoh-config", "Zenoh JSON5 configuration file"),
];

/// One option as `--help` shows it.
#[derive(Debug, Clone, PartialEq)]
struct Flag {
    long: String,
    short: Option<char>,
    aliases: Vec<String>,
    help: String,
}

/// Subcommand names and options of one `--help` page (clap's layout: `Commands:` and
/// `Options:` sections; an option's help on its line or, for a long help, on the lines below).
fn parse_help(text: &str) -> (Vec<String>, Vec<Flag>) {
    let (mut commands, mut flags, mut section) = (Vec::new(), Vec::<Flag>::new(), "");
    // The whole text block of the option being read: its help line, `[default: …]`, `[aliases: …]`.
    let mut block = String::new();
    let finish = |flags: &mut Vec<Flag>, block: &mut String| {
        if let Some(flag) = flags.last_mut() {
            flag.aliases = alias_list(block);
        }
        block.clear();
    };
    for line in text.lines() {
        if !line.starts_with(' ') && line.ends_with(':') {
            finish(&mut flags, &mut block);
            section = if line == "Commands:" {
                "commands"
            } else if line == "Options:" {
                "options"
            } else {
                ""
            };
            continue;
        }
        let trimmed = line.trim_start();
        match section {
            "commands" if line.starts_with("  ") && !line.starts_with("   ") => {
                let name = trimmed.split_whitespace().next().unwrap_or("");
                if !name.is_empty() && name != "help" {
                    commands.push(name.to_owned());
                }
            }
            "options" if trimmed.starts_with('-') => {
                finish(&mut flags, &mut block);
                let (short, rest) = match trimmed.strip_prefix('-').and_then(|r| r.chars().next()) {
                    Some(c) if c != '-' => (Some(c), trimmed[2..].trim_start_matches(", ")),
                    _ => (None, trimmed),
                };
                let Some(rest) = rest.strip_prefix("--") else { continue };
                let long: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').collect();
                // The help starts after the value name (`<NAME>`, `<NAME>...`) and the padding.
                let after = rest[long.len()..].trim_start();
                let after = if after.starts_with('<') { after.split_once('>').map_or("", |(_, r)| r) } else { after };
                let help = after.trim_start_matches("...").trim().to_owned();
                block.push_str(&help);
                flags.push(Flag { long, short, aliases: Vec::new(), help });
            }
            "options" if !trimmed.is_empty() => {
                if let Some(flag) = flags.last_mut() {
                    if flag.help.is_empty() {
                        flag.help = trimmed.to_owned();
                    }
                    block.push(' ');
                    block.push_str(trimmed);
                }
            }
            _ => {}
        }
    }
    finish(&mut flags, &mut block);
    (commands, flags)
}

/// `[aliases: --a, --b]` (or `[alias: --a]`) at the end of a help line.
fn alias_list(help: &str) -> Vec<String> {
    let Some(start) = help.find("[alias") else { return Vec::new() };
    let list = &help[start..];
    let list = &list[list.find(':').map_or(0, |i| i + 1)..list.find(']').unwrap_or(list.len())];
    list.split(',').map(|a| a.trim().trim_start_matches("--").to_owned()).filter(|a| !a.is_empty()).collect()
}

/// Every command path (`""` is the root) with its options.
fn command_tree() -> BTreeMap<String, Vec<Flag>> {
    fn walk(path: Vec<String>, tree: &mut BTreeMap<String, Vec<Flag>>) {
        let args: Vec<&str> = path.iter().map(String::as_str).chain(["--help"]).collect();
        let output = ferrobot(&args);
        assert!(output.status.success(), "ferrobot {}: {}", args.join(" "), String::from_utf8_lossy(&output.stderr));
        let (commands, flags) = parse_help(&String::from_utf8_lossy(&output.stdout));
        tree.insert(path.join(" "), flags);
        for command in commands {
            let mut next = path.clone();
            next.push(command);
            walk(next, tree);
        }
    }
    let mut tree = BTreeMap::new();
    walk(Vec::new(), &mut tree);
    tree
}

/// Every way the tree breaks "one flag, one meaning", one sentence each.
fn conflicts(tree: &BTreeMap<String, Vec<Flag>>, meanings: &[(&str, &str)]) -> Vec<String> {
    let meaning: BTreeMap<&str, &str> = meanings.iter().copied().collect();
    // name -> (command, help) for the name and every visible alias.
    let mut uses: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    let mut shorts: BTreeMap<char, Vec<(String, String)>> = BTreeMap::new();
    for (command, flags) in tree {
        for flag in flags.iter().filter(|f| f.long != "help" && f.long != "version") {
            for name in std::iter::once(&flag.long).chain(&flag.aliases) {
                uses.entry(name.clone()).or_default().push((command.clone(), flag.help.clone()));
            }
            if let Some(c) = flag.short {
                shorts.entry(c).or_default().push((command.clone(), flag.long.clone()));
            }
        }
    }
    let mut problems = Vec::new();
    for (name, list) in &uses {
        match meaning.get(name.as_str()) {
            Some(phrase) => {
                for (command, help) in list {
                    if !help.to_lowercase().contains(&phrase.to_lowercase()) {
                        problems.push(format!(
                            "`ferrobot {command} --{name}` says \"{help}\", not the meaning of --{name} (\"{phrase}\")"
                        ));
                    }
                }
            }
            None if list.len() > 1 => problems.push(format!(
                "--{name} is used by {} commands ({}) but has no meaning in the table",
                list.len(),
                list.iter().map(|(c, _)| c.as_str()).collect::<Vec<_>>().join(", ")
            )),
            None => {}
        }
    }
    for (c, list) in &shorts {
        let longs: std::collections::BTreeSet<&str> = list.iter().map(|(_, l)| l.as_str()).collect();
        if longs.len() > 1 && *c != 'h' && *c != 'V' {
            problems.push(format!("-{c} stands for {}", longs.into_iter().collect::<Vec<_>>().join(" and ")));
        }
    }
    problems
}

#[test]
fn every_flag_name_has_one_meaning_across_the_command_tree() {
    let tree = command_tree();
    // The walk reached the whole tree, so the check below cannot pass by reading nothing.
    assert!(tree.len() > 50, "{} commands", tree.len());
    for path in ["sim run", "swarm orca", "bt run", "kin cspace-prm", "plan sample", "rl train", "task run"] {
        assert!(tree.contains_key(path), "`{path}` missing from {:?}", tree.keys().collect::<Vec<_>>());
    }
    let orca = &tree["swarm orca"];
    let robots = orca.iter().find(|f| f.long == "robots").expect("swarm orca --robots");
    assert_eq!(robots.aliases, ["agents"], "{robots:?}");
    let problems = conflicts(&tree, MEANINGS);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The checker itself: a second meaning for `--nodes`, a shared flag missing from the table and
/// a short flag standing for two names are each reported.
#[test]
fn the_meaning_check_catches_a_second_meaning() {
    let flag = |long: &str, short: Option<char>, help: &str| Flag {
        long: long.into(),
        short,
        aliases: alias_list(help),
        help: help.into(),
    };
    let mut tree = BTreeMap::new();
    tree.insert("kin cspace-prm".to_owned(), vec![flag("nodes", None, "Collision-free roadmap nodes [default: 400]")]);
    tree.insert("bt check".to_owned(), vec![flag("nodes", None, "`<TreeNodesModel>` files declaring user nodes")]);
    assert_eq!(
        conflicts(&tree, MEANINGS),
        [
            "`ferrobot bt check --nodes` says \"`<TreeNodesModel>` files declaring user nodes\", not the meaning of --nodes (\"roadmap nodes\")"
        ]
    );
    let mut tree = BTreeMap::new();
    tree.insert("a".to_owned(), vec![flag("width", Some('w'), "Width (m)")]);
    tree.insert("b".to_owned(), vec![flag("width", None, "Width (px)"), flag("wide", Some('w'), "Wide")]);
    assert_eq!(
        conflicts(&tree, MEANINGS),
        ["--width is used by 2 commands (a, b) but has no meaning in the table", "-w stands for wide and width"]
    );
    let (commands, flags) = parse_help(
        "Options:\n  -o, --output <OUTPUT>  Output PNG [aliases: --out]\n      --robots <AGENTS>\n          Robots on the circle\n",
    );
    assert!(commands.is_empty());
    assert_eq!(
        flags,
        [flag("output", Some('o'), "Output PNG [aliases: --out]"), flag("robots", None, "Robots on the circle")]
    );
}

/// The older spellings still parse (scripts, the README and CI use them).
#[test]
fn older_flag_spellings_still_work() {
    let run = |flag: &str| {
        let mut v = json(&ferrobot(&["swarm", "flock", flag, "20", "--steps", "2", "--json"]));
        v.as_object_mut().expect("an object").remove("ms_per_step"); // a timing
        v
    };
    assert_eq!(run("--agents"), run("--robots"), "--agents is --robots");
    assert_eq!(run("--robots")["agents"], 20);
    for (command, old) in [
        (&["bt", "check", "--nodes", "x.xml", "--help"][..], "--nodes"),
        (&["bt", "run", "--jsonl", "x.jsonl", "--help"][..], "--jsonl"),
        (&["bt", "bench", "--pairs", "1", "--help"][..], "--pairs"),
        (&["plan", "sample", "--planner", "rrt", "--help"][..], "--planner"),
        (&["rl", "train", "--out", "d", "--help"][..], "--out"),
    ] {
        let output = ferrobot(command);
        assert!(output.status.success(), "{old}: {}", String::from_utf8_lossy(&output.stderr));
    }
    // A flag that never existed is still refused, so the loop above would notice a lost alias.
    assert!(!ferrobot(&["bt", "bench", "--pears", "1", "--help"]).status.success());
}
