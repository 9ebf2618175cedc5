//! The inputs behind a session's numbers: which calibration and mounting
//! version of each node a run uses, and the run record that ties its results
//! to them.
//!
//! A session records its versions the first time it is calibrated, aligned
//! or fused; from then on every run of the session uses them, whatever was
//! calibrated or aligned since for other sessions, unless the caller asks
//! for the nodes' latest calibrations ([`InputChoice::Latest`]), and then
//! the changes are returned for the caller to report.

use crate::error::{PipelineError, Result};
use inkine_calib::{Mounting, NodeCalibration};
use inkine_store::{
    CalibrationId, MountingId, NewRun, RunId, RunInput, SessionId, Store, provenance::SessionInput,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Which calibrations a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputChoice {
    /// The versions the session recorded; a node without one takes its
    /// latest calibration, which the session then records.
    #[default]
    Recorded,
    /// Every node's latest calibration, recorded as the session's from now
    /// on (the session's own mountings stay).
    Latest,
}

/// One node's inputs for a run, its model ready to use.
#[derive(Debug, Clone)]
pub struct NodeInput {
    /// The calibration version.
    pub calibration: CalibrationId,
    /// The session's mounting version, if it has its own.
    pub mounting: Option<MountingId>,
    /// The calibration's model with the session's mounting in it.
    pub model: Arc<NodeCalibration>,
}

/// A change of a session's recorded inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct InputChange {
    /// The node.
    pub node: u8,
    /// The calibration the session recorded before (`None`: none yet).
    pub from: Option<CalibrationId>,
    /// The one it records now.
    pub to: CalibrationId,
}

/// Every node's inputs for a run of one session.
#[derive(Debug, Clone)]
pub struct SessionInputs {
    /// The session.
    pub session: SessionId,
    /// By node.
    pub nodes: BTreeMap<u8, NodeInput>,
    /// What changed in the session's record to get them.
    pub changes: Vec<InputChange>,
}

impl SessionInputs {
    /// The models, by node.
    pub fn models(&self) -> BTreeMap<u8, Arc<NodeCalibration>> {
        self.nodes
            .iter()
            .map(|(&n, i)| (n, i.model.clone()))
            .collect()
    }

    /// The run's record of its inputs.
    pub fn run_inputs(&self) -> Vec<RunInput> {
        self.nodes
            .iter()
            .map(|(&node, i)| RunInput {
                node,
                calibration: i.calibration,
                mounting: i.mounting,
            })
            .collect()
    }
}

/// The inputs of `session` for `nodes`, recording in the session what it did
/// not record yet (or, for [`InputChoice::Latest`], what changed). Fails,
/// naming the node, when a node has no calibration at all, before anything
/// is recorded.
pub fn resolve(
    store: &mut Store,
    session: SessionId,
    nodes: impl IntoIterator<Item = u8>,
    choice: InputChoice,
) -> Result<SessionInputs> {
    let recorded: BTreeMap<u8, SessionInput> = store
        .session_inputs(session)?
        .into_iter()
        .map(|i| (i.node, i))
        .collect();
    let mut wanted: BTreeMap<u8, (CalibrationId, Option<MountingId>)> = BTreeMap::new();
    let mut changes = Vec::new();
    for node in nodes {
        if wanted.contains_key(&node) {
            continue;
        }
        let before = recorded.get(&node).copied();
        let had = before.and_then(|i| i.calibration);
        let calibration = match (choice, had) {
            (InputChoice::Recorded, Some(c)) => c,
            _ => store
                .latest_calibration(node)?
                .ok_or(PipelineError::NoCalibration { node })?,
        };
        if had != Some(calibration) {
            changes.push(InputChange {
                node,
                from: had,
                to: calibration,
            });
        }
        wanted.insert(node, (calibration, before.and_then(|i| i.mounting)));
    }
    for c in &changes {
        store.set_session_calibration(session, c.to)?;
    }
    let mut out = BTreeMap::new();
    for (node, (calibration, mounting)) in wanted {
        let mut model: NodeCalibration = store.calibration_model(calibration)?;
        if let Some(m) = mounting {
            model.mounting = store.mounting::<Mounting>(m)?;
        }
        model
            .check()
            .map_err(|source| PipelineError::Model { node, source })?;
        out.insert(
            node,
            NodeInput {
                calibration,
                mounting,
                model: Arc::new(model),
            },
        );
    }
    Ok(SessionInputs {
        session,
        nodes: out,
        changes,
    })
}

/// The software that makes the results, as runs record it.
pub fn software_version() -> String {
    format!("inkine-pipeline {}", env!("CARGO_PKG_VERSION"))
}

/// Records a run of `kind` over `inputs`, with its mode and settings.
pub fn record_run(
    store: &mut Store,
    inputs: &SessionInputs,
    kind: &str,
    mode: Option<&str>,
    settings: String,
) -> Result<RunId> {
    Ok(store.add_run(&NewRun {
        session: inputs.session,
        kind: kind.to_owned(),
        mode: mode.map(str::to_owned),
        settings,
        software_version: software_version(),
        inputs: inputs.run_inputs(),
    })?)
}

/// Stores the flags of the session's calibrations (their fits, and their
/// age at the session's date) as raised by `run`, replacing earlier ones.
pub fn record_calibration_flags(
    store: &mut Store,
    session: &inkine_store::Session,
    inputs: &SessionInputs,
    run: RunId,
) -> Result<()> {
    let mut flags = Vec::new();
    for input in inputs.nodes.values() {
        let version = store.calibration_version(input.calibration)?;
        flags.extend(
            crate::plausibility::calibration_flags(
                &input.model,
                &version.created_at,
                &session.info.date,
            )
            .into_iter()
            .map(|f| inkine_store::QualityFlag {
                run: Some(run),
                ..f
            }),
        );
    }
    store.replace_session_flags(session.id, inkine_store::FlagScope::Calibration, &flags)?;
    Ok(())
}
