//! Hostile case files: 100 000 mutated case files through the parser and
//! validator. None may panic, and every refusal must name a key (or
//! table) or a line of the file.

use dropsph::case::{Case, build};

/// The seeds: every shipped case file and verification case texts.
fn seeds() -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut v = vec![std::fs::read_to_string(root.join("default.toml")).unwrap()];
    let mut paper: Vec<_> = ["paper", "verify"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    paper.sort();
    for p in paper {
        v.push(std::fs::read_to_string(p).unwrap());
    }
    v.push(dropsph::verify::cases::drop_case_text(
        "drop", 2, 16.0, 10.0, 1.8, 0.1, 0.2, None,
    ));
    v.push(dropsph::verify::cases::drop_case_text(
        "drop3", 3, 10.0, 83.0, 1.8, 0.1, 0.2, None,
    ));
    v.push(dropsph::verify::contact::lens_text(
        2,
        20.0,
        [1.0, 1.0, 1.0],
        1.0,
        true,
    ));
    v
}

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const VALUES: [&str; 24] = [
    "-1",
    "0",
    "1",
    "2",
    "3",
    "0.5",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "\"x\"",
    "\"\"",
    "[]",
    "[1.0, 2.0, 3.0, 4.0]",
    "[0.0, 0.0]",
    "true",
    "{}",
    "[[1]]",
    "18446744073709551615",
    "-9223372036854775808",
    "\"fuel\"",
    "\"air\"",
];

fn mutate(text: &str, r: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + r.below(4) {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let i = r.below(lines.len());
        match r.below(10) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            2 | 3 => {
                if let Some((k, _)) = lines[i].split_once('=') {
                    let v = if r.below(3) == 0 {
                        format!("{:e}", f64::from_bits(r.next()))
                    } else {
                        VALUES[r.below(VALUES.len())].to_string()
                    };
                    lines[i] = format!("{k}= {v}");
                }
            }
            4 => {
                // a typo in a key or a table name
                let mut c: Vec<char> = lines[i].chars().collect();
                if !c.is_empty() {
                    let j = r.below(c.len().min(12));
                    match r.below(3) {
                        0 => {
                            c.remove(j);
                        }
                        1 => c.insert(j, (b'a' + r.below(26) as u8) as char),
                        _ => {
                            let k = (j + 1).min(c.len() - 1);
                            c.swap(j, k)
                        }
                    }
                }
                lines[i] = c.into_iter().collect();
            }
            5 => {
                let j = r.below(lines.len());
                lines.swap(i, j);
            }
            6 => {
                // a random line of printable or arbitrary bytes
                let n = r.below(30);
                let s: String = (0..n)
                    .map(|_| {
                        if r.below(4) == 0 {
                            char::from_u32(r.below(0x3000) as u32).unwrap_or('?')
                        } else {
                            (b' ' + r.below(95) as u8) as char
                        }
                    })
                    .collect();
                lines.insert(i, s);
            }
            7 => {
                // a known key in a known table, with a random value
                let keys = [
                    "[numerics]\ncfl",
                    "[numerics]\nh_over_dx",
                    "[numerics]\nfixed_dt",
                    "[case]\ncheckpoints_kept",
                    "[case]\nframe_interval",
                    "[resolution]\ndx",
                    "[droplet]\nresolution",
                    "[droplet]\nchannel_height",
                    "[[wall]]\nface",
                    "[[open]]\nkind",
                    "[[region]]\nradius",
                    "[initial]\nload_time",
                ];
                let v = VALUES[r.below(VALUES.len())];
                lines.push(format!("{} = {v}", keys[r.below(keys.len())]));
            }
            8 => {
                let n = r.below(lines.len() + 1);
                lines.truncate(n);
            }
            _ => {
                // cut a line short
                let c: Vec<char> = lines[i].chars().collect();
                let n = r.below(c.len() + 1);
                lines[i] = c[..n].iter().collect();
            }
        }
    }
    lines.join("\n")
}

/// A refusal names a key or table, or a line (`file:N:`).
fn names_key_or_line(msg: &str) -> bool {
    if msg.contains("key `") || msg.contains("table `") {
        return true;
    }
    msg.strip_prefix("fuzz.toml:")
        .and_then(|r| r.split(':').next())
        .is_some_and(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()))
}

#[test]
fn hundred_thousand_mutated_case_files_never_panic_and_every_refusal_names_a_key_or_line() {
    let seeds = seeds();
    for s in &seeds {
        Case::parse(s, "seed", &[]).expect("every seed is a valid case");
    }
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut accepted, mut refused, mut built) = (0usize, 0usize, 0usize);
    let mut unnamed = Vec::new();
    let n = 100_000;
    for k in 0..n {
        let text = mutate(&seeds[k % seeds.len()], &mut r);
        let out = std::panic::catch_unwind(|| match Case::parse(&text, "fuzz.toml", &[]) {
            Ok(c) => {
                let c = c.resolve();
                let _ = c.warnings();
                // the resolved case reads back as the same case
                let again = Case::parse(&c.to_toml(), "resolved", &[])
                    .map(|a| a.resolve().to_toml() == c.to_toml());
                Ok((c, again))
            }
            Err(e) => Err(e.to_string()),
        });
        match out {
            Err(_) => panic!("the parser panicked on case file #{k}:\n{text}"),
            Ok(Ok((c, again))) => {
                accepted += 1;
                assert!(
                    matches!(again, Ok(true)),
                    "case file #{k}: its resolved case does not read back the same ({again:?}):\n{text}"
                );
                // build a few small accepted ones: no panic there either
                if accepted % 25 == 0 {
                    let d = c.dx();
                    let cells: f64 = (0..c.case.dim)
                        .map(|a| (c.domain.hi[a] - c.domain.lo[a]) / d)
                        .product();
                    if cells < 5e4 {
                        let b = std::panic::catch_unwind(|| match c.case.dim {
                            2 => build::simulation::<2>(&c, "fuzz").map(|_| ()),
                            _ => build::simulation::<3>(&c, "fuzz").map(|_| ()),
                        });
                        assert!(b.is_ok(), "building case file #{k} panicked:\n{text}");
                        built += 1;
                    }
                }
            }
            Ok(Err(msg)) => {
                refused += 1;
                if !names_key_or_line(&msg) && unnamed.len() < 20 {
                    unnamed.push(format!("#{k}: {msg}"));
                }
            }
        }
    }
    println!("{n} mutated case files: {accepted} accepted ({built} built), {refused} refused");
    assert!(
        unnamed.is_empty(),
        "refusals that name neither a key nor a line:\n{}",
        unnamed.join("\n")
    );
    assert!(
        accepted > 1000 && refused > 10_000,
        "the mutations test both sides"
    );
}

/// The classes that used to run silently wrong: a drop outside the domain
/// (refused) or cut by its faces (warned: a sessile drop sits on a wall on
/// purpose), a zero or denormal tension in a droplet case, and negative
/// values inside `[droplet]` or in its fluids. Each refusal names the key
/// it concerns, on every seed it applies to.
#[test]
fn silently_wrong_cases_are_refused_with_their_key() {
    let seeds = seeds();
    let mut checked = 0;
    for s in &seeds {
        let case = Case::parse(s, "seed", &[]).unwrap();
        let mut bad: Vec<(Vec<String>, String)> = Vec::new();
        if let Some(d) = &case.droplet {
            for (k, f) in case.fluid.iter().enumerate() {
                if f.name == d.liquid || f.name == d.gas {
                    bad.push((
                        vec![format!("fluid.{k}.density=-800.0")],
                        format!("fluid[{k}].density"),
                    ));
                }
            }
            for pair in case.surface_tension.keys() {
                let (a, b) = pair.split_once('-').unwrap();
                if [a, b].contains(&d.liquid.as_str()) && [a, b].contains(&d.gas.as_str()) {
                    for v in ["0.0", "1e-310", "-0.03"] {
                        bad.push((
                            vec![format!("surface_tension.{pair}={v}")],
                            format!("surface_tension.{pair}"),
                        ));
                    }
                }
            }
            for k in ["d0", "u0", "resolution", "channel_length", "relax_time"] {
                bad.push((vec![format!("droplet.{k}=-1.0")], format!("droplet.{k}")));
            }
        } else if let Some(ri) = case.region.iter().position(|r| r.radius.is_some()) {
            let (lo, hi) = (&case.domain.lo, &case.domain.hi);
            let d = lo.len();
            let mid: Vec<f64> = (0..d).map(|k| 0.5 * (lo[k] + hi[k])).collect();
            let vec = |v: &[f64]| {
                format!(
                    "[{}]",
                    v.iter()
                        .map(|x| format!("{x:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            let mut outside = mid.clone();
            outside[0] = hi[0] + 1.0;
            bad.push((
                vec![format!("region.{ri}.center={}", vec(&outside))],
                format!("region[{ri}].center"),
            ));
            // through a face: accepted (a sessile drop), with a warning
            let mut through = mid.clone();
            through[d - 1] = lo[d - 1] + 0.1 * (hi[d - 1] - lo[d - 1]);
            let set = vec![format!("region.{ri}.center={}", vec(&through))];
            let c = Case::parse(s, "t.toml", &set).unwrap().resolve();
            assert!(
                c.warnings()
                    .iter()
                    .any(|w| w.contains(&format!("region[{ri}]")) && w.contains("cut")),
                "{set:?}: {:?}",
                c.warnings()
            );
            checked += 1;
        }
        for (sets, key) in bad {
            match Case::parse(s, "t.toml", &sets) {
                Ok(_) => panic!("accepted: {sets:?} on {}", case.case.name),
                Err(e) => {
                    let e = e.to_string();
                    assert!(e.contains(&format!("key `{key}`")), "{sets:?}: {e}");
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 60, "{checked} refusals checked");
}

/// The same classes drawn at random (2 000 draws over the seeds): a
/// region's centre pushed out of the domain by a random distance along a
/// random axis and side, the droplet's tension set to a random zero,
/// negative, denormal or non-finite value, a random `[droplet]` length,
/// speed or time set negative or non-finite. Every one is refused naming
/// its key; a centre moved only through a face is accepted with a warning.
#[test]
fn random_silently_wrong_values_are_refused_with_their_key() {
    let seeds = seeds();
    let cases: Vec<Case> = seeds
        .iter()
        .map(|s| Case::parse(s, "seed", &[]).unwrap())
        .collect();
    let mut r = Rng(0x2545_f491_4f6c_dd1d);
    let tensions = [
        "0.0", "-0.0", "1e-310", "5e-324", "-0.03", "-1e300", "nan", "-inf",
    ];
    let bad_numbers = ["-1.0", "-1e-300", "-1e300", "nan", "-inf", "-0.5"];
    let droplet_keys = ["d0", "u0", "resolution", "channel_length", "relax_time"];
    let (mut refused, mut warned) = (0, 0);
    for draw in 0..2000 {
        let k = r.below(seeds.len());
        let (s, case) = (&seeds[k], &cases[k]);
        let (sets, key): (Vec<String>, String) = if let Some(d) = &case.droplet {
            if r.below(2) == 0 {
                let pair = case
                    .surface_tension
                    .keys()
                    .find(|p| {
                        let (a, b) = p.split_once('-').unwrap();
                        [a, b].contains(&d.liquid.as_str()) && [a, b].contains(&d.gas.as_str())
                    })
                    .expect("a droplet case has its pair's tension")
                    .clone();
                let v = tensions[r.below(tensions.len())];
                (
                    vec![format!("surface_tension.{pair}={v}")],
                    format!("surface_tension.{pair}"),
                )
            } else {
                let key = droplet_keys[r.below(droplet_keys.len())];
                let v = bad_numbers[r.below(bad_numbers.len())];
                (vec![format!("droplet.{key}={v}")], format!("droplet.{key}"))
            }
        } else if let Some(ri) = case.region.iter().position(|g| g.radius.is_some()) {
            let (lo, hi) = (&case.domain.lo, &case.domain.hi);
            let d = lo.len();
            let mut c: Vec<f64> = (0..d).map(|a| 0.5 * (lo[a] + hi[a])).collect();
            let axis = r.below(d);
            let len = hi[axis] - lo[axis];
            // a random fraction of the length beyond the face, or inside
            // the first tenth (through the face)
            let f = (r.next() >> 11) as f64 / (1u64 << 53) as f64;
            let outside = r.below(3) != 0;
            let off = if outside {
                (0.01 + 3.0 * f) * len
            } else {
                -0.1 * f * len - 1e-3 * len
            };
            c[axis] = if r.below(2) == 0 {
                hi[axis] + off
            } else {
                lo[axis] - off
            };
            let v = format!(
                "[{}]",
                c.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let sets = vec![format!("region.{ri}.center={v}")];
            if !outside {
                let rc = Case::parse(s, "t.toml", &sets)
                    .unwrap_or_else(|e| panic!("draw {draw}: {sets:?} refused: {e}"))
                    .resolve();
                assert!(
                    rc.warnings()
                        .iter()
                        .any(|w| w.contains(&format!("region[{ri}]"))),
                    "draw {draw}: {sets:?}: no warning: {:?}",
                    rc.warnings()
                );
                warned += 1;
                continue;
            }
            (sets, format!("region[{ri}].center"))
        } else {
            continue;
        };
        match Case::parse(s, "t.toml", &sets) {
            Ok(_) => panic!("draw {draw}: accepted: {sets:?} on {}", case.case.name),
            Err(e) => {
                let e = e.to_string();
                assert!(
                    e.contains(&format!("key `{key}`")),
                    "draw {draw}: {sets:?}: {e}"
                );
                refused += 1;
            }
        }
    }
    assert!(
        refused > 1000 && warned > 50,
        "{refused} refused, {warned} warned"
    );
}
