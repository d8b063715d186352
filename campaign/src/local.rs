//! A simulated fleet on this machine (`stingerctl fleet`): the campaign's robots started as
//! processes on loopback through this process's Zenoh router, or a mesh of several
//! (`--routers N`, [`crate::mesh`]; secure mode: one router, every process with its subject's
//! configuration), and a campaign file loaded with its mine.

use std::path::Path;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_fleet::campaign::{Campaign, CampaignFile};
use stinger_fleet::mine::Mine;
use stinger_proto::fleet::Role;

use crate::launch::{self, Processes, Programs};
use crate::mesh::RouterMesh;
use crate::secure_launch::{self, SecureFleetCerts, SecureOptions};

/// A campaign file, its mine, and the campaign checked against it.
pub fn load(path: &Path) -> Result<(Campaign, Mine)> {
    let file = CampaignFile::from_file(path)?;
    let mine_path = file.mine_path(path);
    let mine = Mine::load(&mine_path).with_context(|| format!("mine of {}", path.display()))?;
    let mut campaign = file.resolve(path, &stinger_fleet::campaign::of_mine::sites_of(&mine))?;
    campaign.mine_digest = Some(mine.digest());
    campaign.drift = Some(mine.drift());
    Ok((campaign, mine))
}

/// A simulated fleet running on this machine: its processes and a session on its router.
pub struct LocalFleet {
    /// The session the campaign runs on: the router's own in plain mode; in secure mode a
    /// client of the router as subject `mission-campaign` (a mission's rights, no more).
    pub fleet: Fleet,
    /// The robots' processes, by `role/id`.
    pub procs: Processes,
    /// The (first) router's endpoint.
    pub endpoint: String,
    /// Plain mode: the routers, the first of them the campaign's session (one unless
    /// [`start_fleet_with_routers`] asked for more). Secure mode: none (`router` below).
    pub mesh: Option<RouterMesh>,
    /// Secure mode: the certificates and configurations (removed on drop unless kept).
    pub certs: Option<SecureFleetCerts>,
    /// Secure mode: the router's session (this process), apart from the campaign's.
    pub router: Option<zenoh::Session>,
}

/// How to start a local fleet.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// The programs.
    pub programs: Programs,
    /// Time scale of every robot.
    pub time_scale: f64,
    /// Show the robots' log lines.
    pub robot_logs: bool,
    /// Extra arguments for every Stinger agent.
    pub agent_args: Vec<String>,
    /// Secure mode (`None`: a plain loopback network).
    pub secure: Option<SecureOptions>,
}

/// The Zenoh flags of a child on the local fleet: a client of this process's routers (the
/// first it connects to that answers).
fn child_net(namespace: &str, endpoints: &[String], time_scale: f64) -> Vec<String> {
    let mut args: Vec<String> = ["--namespace", namespace, "--mode", "client"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for e in endpoints {
        args.extend(["--connect".to_string(), e.clone()]);
    }
    args.extend([
        "--no-scouting".to_string(),
        "--time-scale".to_string(),
        time_scale.to_string(),
    ]);
    args
}

/// Starts the campaign's robots on this machine, through one router, and waits for their
/// liveliness tokens.
pub async fn start_fleet(campaign: &Campaign, options: &LaunchOptions) -> Result<LocalFleet> {
    start_fleet_with_routers(campaign, options, 1).await
}

/// [`start_fleet`] through `routers` meshed routers ([`RouterMesh`]): the robots spread round
/// them in start order (Stingers, deployers, support robots), each a client of every router
/// with its home router first; the campaign on the first. Secure mode takes one router only.
pub async fn start_fleet_with_routers(
    campaign: &Campaign,
    options: &LaunchOptions,
    routers: usize,
) -> Result<LocalFleet> {
    if routers != 1 && options.secure.is_some() {
        bail!(
            "--routers {routers}: secure mode runs one router (its certificate, router-hub); \
             allowed with --secure: 1"
        );
    }
    let certs = match &options.secure {
        Some(secure) => Some(SecureFleetCerts::generate(campaign, secure)?),
        None => None,
    };
    let net = open_network(campaign, certs.as_ref(), routers).await?;
    // Robot number `index` in start order: its routers, its home first.
    let robot_routers = |index: usize| match &net.mesh {
        Some(m) => m.endpoints_for(index),
        None => vec![net.endpoint.clone()],
    };
    // Secure: each robot's own subject configuration (its certificate, password, the policy).
    let subject_net = |subject: &str, index: usize| -> Vec<String> {
        let mut args = child_net(
            &campaign.namespace,
            &robot_routers(index),
            options.time_scale,
        );
        if let Some(c) = &certs {
            args.extend([
                "--zenoh-config".into(),
                c.config(subject).display().to_string(),
            ]);
        }
        args
    };
    let mut procs = spawn_robots(campaign, options, &subject_net)?;
    launch::wait_for_tokens(
        net.fleet.session(),
        &campaign.namespace,
        &robots_of(campaign),
        Duration::from_secs(60),
        &mut procs,
    )
    .await?;
    Ok(LocalFleet {
        fleet: net.fleet,
        procs,
        endpoint: net.endpoint,
        mesh: net.mesh,
        certs,
        router: net.router,
    })
}

/// The campaign's side of the network: its session, the (first) router's endpoint, the mesh
/// (plain mode) or the router's own session (secure mode).
struct Network {
    fleet: Fleet,
    endpoint: String,
    mesh: Option<RouterMesh>,
    router: Option<zenoh::Session>,
}

/// Opens the routers (a mesh of `routers`, or the one secure router) and the campaign's
/// session on them.
async fn open_network(
    campaign: &Campaign,
    certs: Option<&SecureFleetCerts>,
    routers: usize,
) -> Result<Network> {
    let Some(c) = certs else {
        let mesh = RouterMesh::open(routers).await?;
        return Ok(Network {
            fleet: Fleet::from_session(mesh.sessions[0].clone(), &campaign.namespace)?,
            endpoint: mesh.endpoints[0].clone(),
            mesh: Some(mesh),
            router: None,
        });
    };
    let router = ZenohOptions {
        mode: Mode::Router,
        listen: vec![c.endpoint.clone()],
        connect: vec![],
        config_file: Some(c.config(secure_launch::ROUTER)),
        no_scouting: true,
    }
    .open()
    .await?;
    // The campaign is a client of the router with a mission's rights: the router's own
    // session would bypass every check (it may do anything).
    let fleet = Fleet::connect(
        &ZenohOptions {
            mode: Mode::Client,
            listen: vec![],
            connect: vec![c.endpoint.clone()],
            config_file: Some(c.config(secure_launch::CAMPAIGN)),
            no_scouting: true,
        },
        &campaign.namespace,
    )
    .await?;
    Ok(Network {
        fleet,
        endpoint: c.endpoint.clone(),
        mesh: None,
        router: Some(router),
    })
}

/// Starts every robot of the campaign as a process, each with `subject_net(subject, index)`'s
/// network flags (`index` in start order: Stingers, deployers, support robots).
fn spawn_robots(
    campaign: &Campaign,
    options: &LaunchOptions,
    subject_net: &dyn Fn(&str, usize) -> Vec<String>,
) -> Result<Processes> {
    let mine = campaign
        .mine
        .canonicalize()
        .unwrap_or_else(|_| campaign.mine.clone());
    let mine = mine.display().to_string();
    let mut procs = Processes::default();
    let quiet = !options.robot_logs;
    for (i, id) in campaign.robots.stingers.iter().enumerate() {
        // The scenario only sets where the Stinger starts (stowed) and its world's constants:
        // the deployment robot puts it in each site's section (`sim/.../place`), which keeps
        // the rest. Not `paper`: its grip (2 N, for zero gravity) drops a body under gravity.
        let mut args: Vec<String> = ["--id", id, "--holder", "remote", "--scenario", "rectangle"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.extend(["--seed".to_string(), (i + 1).to_string()]);
        args.extend(subject_net(&format!("stinger-{id}"), i));
        args.extend(options.agent_args.iter().cloned());
        procs.procs.push(launch::Proc::spawn(
            &format!("stinger/{id}"),
            &options.programs.agent,
            &args,
            quiet,
        )?);
    }
    // The deployment and support robots take the same flags: their id, the mine, the network.
    let fleet_robots = [
        (
            "deployer",
            &options.programs.deployer,
            &campaign.robots.deployers,
        ),
        (
            "support",
            &options.programs.support,
            &campaign.robots.support,
        ),
    ];
    let mut index = campaign.robots.stingers.len();
    for (role, program, ids) in fleet_robots {
        for id in ids {
            let mut args: Vec<String> =
                vec!["--id".into(), id.clone(), "--mine".into(), mine.clone()];
            if role == "deployer" {
                // Each deployer plans with the arm the campaign file gives it.
                args.extend(stinger_fleet::deployer::arm_flags(
                    &campaign.robots.arm_of(id),
                ));
            }
            if campaign.reserve_zones {
                args.push("--reserve-zones".into());
            }
            args.extend(subject_net(&format!("{role}-{id}"), index));
            index += 1;
            procs.procs.push(launch::Proc::spawn(
                &format!("{role}/{id}"),
                program,
                &args,
                quiet,
            )?);
        }
    }
    Ok(procs)
}

/// Every robot of the campaign, by role.
fn robots_of(campaign: &Campaign) -> Vec<(Role, String)> {
    let r = &campaign.robots;
    [
        (Role::Stinger, &r.stingers),
        (Role::Deployer, &r.deployers),
        (Role::Support, &r.support),
    ]
    .into_iter()
    .flat_map(|(role, ids)| ids.iter().map(move |i| (role, i.clone())))
    .collect()
}
