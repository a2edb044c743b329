//! `campaign::order_shards`: the one definition of the checks that the
//! command line's `merge` and Python's `vsc.alv.merge` make of a set of
//! shards, tried on every order, every gap and every mismatch of small
//! campaigns.

use alv_pitch::campaign::{order_shards, Campaign, Shard, ShardPart};
use alv_pitch::error::{CampaignFault, InputError, Refusal};
use alv_pitch::Autopilot;

fn part(k: usize, n: usize) -> ShardPart {
    ShardPart {
        source: format!("shards[{k}]").into(),
        campaign: Campaign {
            laws: vec![Autopilot::Csm, Autopilot::Dsm],
            runs: 10,
            seed: 7,
            shard: Shard::new(k, n).unwrap(),
        },
        scenario: "ab".repeat(32),
    }
}

/// The next permutation of `v` in lexicographic order, or `false` after the last.
fn next_permutation(v: &mut [usize]) -> bool {
    let Some(i) = (1..v.len()).rev().find(|&i| v[i - 1] < v[i]) else {
        return false;
    };
    let j = (i..v.len()).rev().find(|&j| v[j] > v[i - 1]).unwrap();
    v.swap(i - 1, j);
    v[i..].reverse();
    true
}

#[test]
fn every_order_of_a_complete_set_is_put_in_shard_order() {
    for n in 1..=5 {
        let mut ks: Vec<usize> = (1..=n).collect();
        loop {
            let parts: Vec<ShardPart> = ks.iter().map(|&k| part(k, n)).collect();
            let order = order_shards(&parts, "campaign.json").unwrap();
            let got: Vec<usize> = order.iter().map(|&i| parts[i].campaign.shard.k()).collect();
            assert_eq!(got, (1..=n).collect::<Vec<_>>(), "{ks:?}");
            if !next_permutation(&mut ks) {
                break;
            }
        }
    }
}

#[test]
fn every_gap_is_named_as_ranges_of_the_missing_shards() {
    let n = 7;
    // Every subset of 1..=7 but the whole: the missing shards, as ranges.
    for mask in 1u32..(1 << n) - 1 {
        let have: Vec<usize> = (1..=n).filter(|k| mask & (1 << (k - 1)) != 0).collect();
        let parts: Vec<ShardPart> = have.iter().rev().map(|&k| part(k, n)).collect();
        let e = order_shards(&parts, "campaign.json").unwrap_err();
        let InputError::Option { reason, .. } = &e else {
            panic!("{e}")
        };
        let Refusal::MissingShards { missing, n: m } = &**reason else {
            panic!("{e}")
        };
        assert_eq!(*m, n);
        let mut expanded: Vec<usize> = missing.iter().flat_map(|&(a, b)| a..=b).collect();
        expanded.extend(&have);
        expanded.sort_unstable();
        assert_eq!(expanded, (1..=n).collect::<Vec<_>>(), "{have:?}: {e}");
        // Ranges are maximal: none touches the next.
        assert!(missing.windows(2).all(|w| w[0].1 + 1 < w[1].0), "{missing:?}");
    }
}

#[test]
fn a_repeat_or_a_mismatch_is_refused_naming_both_sources() {
    let e = order_shards(&[part(2, 3), part(1, 3), part(2, 3), part(3, 3)], "campaign.json").unwrap_err();
    assert_eq!(
        e.to_string(),
        "shards: shard 2/3 is given twice (shards[2] and shards[2])"
    );
    assert!(order_shards(&[], "campaign.json").is_err());
    let other = |f: &dyn Fn(&mut ShardPart)| {
        let mut p = part(2, 2);
        f(&mut p);
        p.source = "other".into();
        order_shards(&[part(1, 2), p], "campaign.json").unwrap_err()
    };
    for change in [
        &(|p: &mut ShardPart| p.campaign.seed = 8) as &dyn Fn(&mut ShardPart),
        &|p| p.campaign.runs = 11,
        &|p| p.campaign.laws = vec![Autopilot::Dsm],
        &|p| p.campaign.shard = Shard::new(2, 3).unwrap(),
    ] {
        let e = other(change);
        assert!(
            matches!(&e, InputError::Campaign { fault, .. } if matches!(**fault, CampaignFault::OtherCampaign { .. })),
            "{e}"
        );
        assert!(
            e.to_string()
                .starts_with("other/campaign.json: belongs to another campaign"),
            "{e}"
        );
    }
    let e = other(&|p| p.scenario = "cd".repeat(32));
    assert_eq!(
        e.to_string(),
        "other/campaign.json: was run with another scenario than shards[1] (fingerprints differ)"
    );
    // An in-memory source (no file): the label alone.
    let mut p = part(2, 2);
    p.campaign.seed = 9;
    let e = order_shards(&[part(1, 2), p], "").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("shards[2]: belongs to another campaign"),
        "{e}"
    );
}
