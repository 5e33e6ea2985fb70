//! Unit tests of the batch that read its private state (flag words).

use std::time::Duration;

use super::*;

fn pooled_batch(n: usize, threads: usize) -> (Batch, Vec<f32>) {
    let params = crate::FamilyParams {
        n_ships: 3,
        ..Default::default()
    };
    let source = ScenarioSource::parse("multi_ship", &params).unwrap();
    let mut b = Batch::new(
        n,
        EnvConfig::default(),
        ShieldConfig::default(),
        source,
        Autoreset::NextStep,
        threads,
    )
    .unwrap();
    let mut obs = vec![0.0; n * b.observation_len()];
    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
    b.reset(&seeds, &mut obs).unwrap();
    (b, obs)
}

/// Where the homes split a flag line the step keeps flags and `ended` as words and sets
/// them after the join: the columns and `ended` are those of a batch that writes them
/// directly, step by step, across episode ends and shield interventions.
#[test]
fn flag_words_give_the_flags_written_directly() {
    assert!(homes_split_flag_lines(64, 2) && homes_split_flag_lines(200, 3));
    assert!(!homes_split_flag_lines(256, 2) && !homes_split_flag_lines(64, 1));
    let n = 64;
    let (mut words, mut obs_w) = pooled_batch(n, 2);
    let (mut direct, mut obs_d) = pooled_batch(n, 1);
    assert!(!words.flag_words.is_empty() && direct.flag_words.is_empty());
    assert!(words.parallel());
    let (mut ends, mut interventions) = (0, 0);
    for step in 0..1500 {
        let actions: Vec<Action> = (0..n)
            .map(|i| {
                let x = (i * 7 + step) as f64;
                Action::Continuous([(x * 0.37).sin(), (x * 0.11).cos()])
            })
            .collect();
        words.step(&actions, &mut obs_w).unwrap();
        direct.step(&actions, &mut obs_d).unwrap();
        assert_eq!(words.ended(), direct.ended(), "step {step}");
        let (w, d) = (words.columns(), direct.columns());
        assert_eq!(w.flag_block(), d.flag_block(), "step {step}");
        for (i, o) in words.outcomes().iter().enumerate() {
            let flag = |c: FlagColumn| w.flag(c)[i];
            assert_eq!(
                (flag(FlagColumn::Terminated), flag(FlagColumn::Intervened)),
                o.as_ref()
                    .map_or((false, false), |o| (o.terminated, o.filter.intervened)),
                "env {i} step {step}"
            );
        }
        ends += words.ended().iter().filter(|&&e| e).count();
        interventions += w
            .flag(FlagColumn::Intervened)
            .iter()
            .filter(|&&f| f)
            .count();
    }
    assert!(
        ends > 0 && interventions > 0,
        "{ends} ends, {interventions} interventions"
    );
}

/// An overlapped step is the step: the caller's work in between (here a sleep, as long as
/// the helper needs for its whole share) changes nothing, serial or on the pool, and the
/// step is joined even when `finish` does not join it; a panic of `during` still
/// completes the step, and poisons the batch.
#[test]
fn an_overlapped_step_is_the_step_and_a_panic_during_it_poisons() {
    for (n, threads) in [(64, 2), (64, 1), (5, 2)] {
        let (mut a, mut obs_a) = pooled_batch(n, threads);
        let (mut b, mut obs_b) = pooled_batch(n, threads);
        let actions: Vec<Action> = (0..n)
            .map(|i| Action::Continuous([(i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()]))
            .collect();
        for k in 0..30 {
            a.step(&actions, &mut obs_a).unwrap();
            let sleep = || {
                if k % 3 == 0 {
                    std::thread::sleep(Duration::from_micros(300));
                }
                k
            };
            let (during, joined) = if k % 2 == 0 {
                b.step_overlapped(&actions, &mut obs_b, sleep, |join| join())
                    .unwrap()
            } else {
                // Not joined by `finish` (or joined twice): the step is joined all the same.
                let (during, _) = b
                    .step_overlapped(&actions, &mut obs_b, sleep, |_| ())
                    .unwrap();
                let twice = |join: &mut (dyn FnMut() -> Result<(), BatchError> + Send)| {
                    join().and_then(|()| join())
                };
                a.step(&actions, &mut obs_a).unwrap();
                let (_, second) = b
                    .step_overlapped(&actions, &mut obs_b, || (), twice)
                    .unwrap();
                (during, second)
            };
            assert_eq!(during, k);
            assert!(joined.is_ok());
            assert_eq!(obs_a, obs_b, "n {n} threads {threads} step {k}");
            assert_eq!(a.outcomes(), b.outcomes());
        }
        let before: Vec<u64> = b.seeds().collect();
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            b.step_overlapped(&actions, &mut obs_b, || panic!("during"), |join| join())
        }));
        assert!(caught.is_err());
        assert_eq!(b.step(&actions, &mut obs_b), Err(BatchError::Poisoned));
        // The abandoned step ran: its episodes moved on.
        a.step(&actions, &mut obs_a).unwrap();
        assert_eq!(obs_a, obs_b, "the abandoned step completed");
        let seeds: Vec<Option<u64>> = before.iter().map(|&s| Some(s)).collect();
        b.reset(&seeds, &mut obs_b).unwrap();
        b.step(&actions, &mut obs_b).unwrap();
    }
}

/// A panic in one world on the pool comes back to the caller as that panic, leaves the
/// batch poisoned until a full reset, and the pool steps on after it.
#[test]
#[cfg(feature = "fault-injection")]
fn a_panic_on_the_pool_is_the_callers_and_poisons_the_batch() {
    let n = 64;
    let (mut b, mut obs) = pooled_batch(n, 2);
    assert!(b.parallel());
    let hold = vec![Action::Continuous([0.0, 0.0]); n];
    b.step(&hold, &mut obs).unwrap();
    for index in [0, n / 2 + 3, n - 1] {
        b.inject_panic(index);
        let caught =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| b.step(&hold, &mut obs)));
        let payload = caught.expect_err("the step must panic");
        let message = payload.downcast_ref::<&str>().copied().unwrap_or_default();
        assert!(message.contains("deliberate panic"), "{message:?}");
        assert_eq!(b.step(&hold, &mut obs), Err(BatchError::Poisoned));
        let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
        b.reset(&seeds, &mut obs).unwrap();
        for _ in 0..5 {
            b.step(&hold, &mut obs).unwrap();
        }
    }
}
