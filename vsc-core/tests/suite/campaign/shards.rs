//! Shards and their manifests: merged into the whole campaign, what does not
//! fit refused, a manifest read strictly.

use super::*;

#[test]
fn shards_with_manifests_merge_into_the_whole_campaign_and_refuse_what_does_not_fit() {
    let m = measures();
    let whole = Plan {
        runs: 57,
        seed: 8,
        threads: 2,
        ..Plan::default()
    };
    let (one, _) = flown(&whole, &m);
    let fp = "lag x' = -k x + 1, k ~ U[1, 2), RK4 h 0.01, 10 s";
    let shard = |k: usize, n: usize| {
        let plan = Plan {
            shard: Shard::new(k, n).unwrap(),
            ..whole
        };
        let (csv, _) = flown(&plan, &m);
        let man = Manifest::of(&plan, fp, csv.as_bytes()).unwrap();
        // Through its text, as a file beside the table would be.
        assert_eq!(Manifest::parse(&man.to_text()).unwrap(), man);
        (man, csv.into_bytes())
    };
    let mut parts: Vec<_> = (1..=4).map(|k| shard(k, 4)).collect();
    assert_eq!(merge(&parts).unwrap(), one.as_bytes(), "in order");
    parts.reverse();
    assert_eq!(merge(&parts).unwrap(), one.as_bytes(), "in any order");
    // A changed byte, a table cut short.
    let mut changed = parts.clone();
    changed[1].1[30] ^= 1;
    let e = merge(&changed).unwrap_err();
    assert!(
        matches!(e, MergeError::Table { .. }) && e.to_string().contains("SHA-256"),
        "{e}"
    );
    let mut cut = parts.clone();
    let len = cut[0].1.len();
    cut[0].1.truncate(len - 5);
    assert!(merge(&cut).unwrap_err().to_string().contains("SHA-256"));
    // A missing shard, one given twice, one of another campaign.
    let e = merge(&parts[1..]).unwrap_err().to_string();
    assert!(e.contains("missing shard(s) 4/4"), "{e}");
    let mut twice = parts.clone();
    twice[0] = parts[1].clone();
    assert!(merge(&twice).unwrap_err().to_string().contains("given twice"));
    let other = {
        let plan = Plan {
            shard: Shard::new(2, 4).unwrap(),
            seed: 9,
            ..whole
        };
        let (csv, _) = flown(&plan, &m);
        (Manifest::of(&plan, fp, csv.as_bytes()).unwrap(), csv.into_bytes())
    };
    let mut mixed = parts.clone();
    let at = mixed.iter().position(|(m, _)| m.shard.k() == 2).unwrap();
    mixed[at] = other;
    let e = merge(&mixed).unwrap_err();
    assert!(matches!(e, MergeError::Mismatch { field: "seed", .. }), "{e}");
    let mut foreign = parts.clone();
    foreign[0].0.fingerprint = "another loop".into();
    let e = merge(&foreign).unwrap_err();
    assert!(
        matches!(
            e,
            MergeError::Mismatch {
                field: "fingerprint",
                ..
            }
        ),
        "{e}"
    );
    let mut thirds = parts.clone();
    thirds[0] = shard(1, 3);
    assert!(matches!(
        merge(&thirds).unwrap_err(),
        MergeError::Mismatch { field: "shards", .. }
    ));
    assert!(matches!(merge(&[]).unwrap_err(), MergeError::Cover(_)));
    // A table whose rows are not its shard's runs has no manifest.
    let plan = Plan {
        shard: Shard::new(1, 4).unwrap(),
        ..whole
    };
    assert!(Manifest::of(&plan, fp, one.as_bytes())
        .unwrap_err()
        .to_string()
        .contains("rows for its"));
    assert!(Manifest::of(&plan, "two\nlines", b"h\n").is_err());
}

#[test]
fn a_manifest_is_read_strictly_naming_the_line() {
    let plan = Plan {
        runs: 2,
        seed: 1,
        ..Plan::default()
    };
    let text = Manifest::of(&plan, "fp", b"run,x\n0,1\n1,2\n").unwrap().to_text();
    for (bad, line) in [
        (text.replacen("vsc-campaign-shard 1", "something else", 1), 1),
        (text.replacen("runs = 2", "runs = two", 1), 2),
        (text.replacen("shard = 1/1", "shard = 2/1", 1), 4),
        (text.replacen("rows = 2", "rows: 2", 1), 7),
        (text.lines().take(5).collect::<Vec<_>>().join("\n"), 6),
        (format!("{text}extra = 1\n"), 9),
    ] {
        match Manifest::parse(&bad) {
            Err(MergeError::Manifest { line: l, why }) => assert_eq!(l, line, "{why}"),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    let sha = text.lines().last().unwrap().to_owned();
    let upper = text.replace(&sha, &sha.to_uppercase().replace("SHA256 = ", "sha256 = "));
    assert!(matches!(
        Manifest::parse(&upper),
        Err(MergeError::Manifest { line: 8, .. })
    ));
}
