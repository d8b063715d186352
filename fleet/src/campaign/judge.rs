//! The planner's answer for the sites a campaign left undone: a site it refuses with every
//! deployer's arm is reported `skipped` with its reason, even when a fault or a lost robot
//! ended the campaign before anyone carried a Stinger there.

use stinger_plan::{DeployerArm, PlanOutcome};
use stinger_proto::RobotSpec;

use super::file::{Campaign, SiteRef};
use super::report::{SiteOutcome, SiteResult};
use crate::mine::Mine;

/// The planner's refusal of `site` when none of `arms` can hold a brace there (the message a
/// deployer's `place` gives: "no brace at site X: ..."); `None` when one can, or when the site
/// cannot be judged (not in the mine, a request the planner refuses as input).
pub fn refusal(
    mine: &Mine,
    site: &SiteRef,
    spec: &RobotSpec,
    arms: &[DeployerArm],
) -> Option<String> {
    let mut drill = mine.site(&site.id)?.clone();
    drill.depth_m = site.depth_m;
    drill.thrust_n = site.thrust_n;
    let mut message = None;
    for arm in arms {
        match mine.plan_site_with(&drill, spec, arm).ok()? {
            PlanOutcome::Feasible(_) => return None,
            PlanOutcome::Infeasible(i) => {
                message.get_or_insert(i.message);
            }
        }
    }
    message.map(|m| format!("no brace at site {}: {m}", site.id))
}

/// Turns each failed site that was never placed (no plan) into `skipped` when `refused` gives
/// the planner's reason for it, keeping why the campaign did not reach it.
pub fn skip_refused(results: &mut [SiteResult], refused: impl Fn(&str) -> Option<String>) {
    for r in results.iter_mut() {
        let SiteOutcome::Failed { reason: why } = &r.outcome else {
            continue;
        };
        if r.planned_pose.is_some() {
            continue;
        }
        if let Some(reason) = refused(&r.site) {
            r.outcome = SiteOutcome::Skipped {
                reason: format!("{reason} (not reached: {why})"),
            };
        }
    }
}

/// Judges the sites of `campaign` left failed and never placed, with its mine (read again from
/// its file, and only when it is still the mine the deployers were checked against), `spec`
/// and every deployer's arm ([`skip_refused`]); the error says why nothing was judged.
pub fn judge_undone(
    results: &mut [SiteResult],
    campaign: &Campaign,
    spec: &RobotSpec,
) -> Result<(), String> {
    let mine = Mine::load(&campaign.mine).map_err(|e| e.to_string())?;
    if campaign
        .mine_digest
        .as_ref()
        .is_some_and(|d| *d != mine.digest())
    {
        return Err("the mine file changed during the campaign".into());
    }
    let arms: Vec<DeployerArm> = campaign
        .robots
        .deployers
        .iter()
        .map(|d| campaign.robots.arm_of(d))
        .collect();
    skip_refused(results, |id| {
        let site = campaign.sites.iter().find(|s| s.id == id)?;
        refusal(&mine, site, spec, &arms)
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::of_mine::sites_of;
    use crate::mine::koutzi_sample;

    #[test]
    fn a_site_the_planner_refuses_is_skipped_whatever_ended_the_campaign() {
        let mine = koutzi_sample().unwrap();
        let spec = RobotSpec::default();
        let arm = DeployerArm::default();
        let sites = sites_of(&mine);
        // An arm rated for less than the body and its gripper: every site refused.
        let weak = DeployerArm {
            payload_kg: 20.0,
            ..DeployerArm::default()
        };
        let judged: Vec<Option<String>> = sites
            .iter()
            .map(|s| refusal(&mine, s, &spec, &[weak]))
            .collect();
        assert!(judged.iter().all(Option::is_some), "{judged:?}");
        // With two arms a site is refused only when neither braces it: the planner's answer
        // with the default arm decides.
        for s in &sites {
            assert_eq!(
                refusal(&mine, s, &spec, &[weak, arm]).is_some(),
                refusal(&mine, s, &spec, &[arm]).is_some(),
                "{}",
                s.id
            );
        }
        let mut results: Vec<SiteResult> = sites
            .iter()
            .map(|s| {
                let mut r = SiteResult::begin(&s.id, s.station_m, None, 0.0);
                r.outcome = SiteOutcome::Failed {
                    reason: "its Stinger s1 is out of the campaign: deployer d1 lost".into(),
                };
                r
            })
            .collect();
        // The first site was placed and then failed: a fault, not the planner's refusal.
        results[0].planned_pose = Some(Default::default());
        let by_id = |id: &str| {
            let i = sites.iter().position(|s| s.id == id)?;
            judged[i].clone()
        };
        skip_refused(&mut results, by_id);
        for (i, r) in results.iter().enumerate() {
            match &r.outcome {
                SiteOutcome::Failed { .. } if i == 0 => {}
                SiteOutcome::Skipped { reason } if i > 0 => {
                    let why = judged[i].as_deref().unwrap_or("?");
                    assert!(reason.starts_with(why), "{reason}");
                    assert!(reason.contains("deployer d1 lost"), "{reason}");
                }
                other => panic!("site {}: {other:?}", r.site),
            }
        }
    }
}
