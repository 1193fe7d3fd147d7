//! A campaign directory: a campaign spread over shards (`corridor campaign --jobs`, `corridor
//! campaign submit`), its manifest, and which of its shards are done — what resuming a
//! campaign, `corridor campaign status` and merging a campaign directory read.
//!
//! Layout of a campaign directory `DIR` of `N` shards:
//!
//! ```text
//! DIR/campaign.manifest.json                  the campaign's parameters and N (CampaignManifest)
//! DIR/shards/shard-K-of-N/campaign.json       shard K's report (K = 0..N-1)
//! DIR/campaign.json, DIR/campaign.md          the merged report, once every shard is done
//! ```
//!
//! Reports are written atomically (a temporary file renamed into place), so a shard killed
//! mid-run leaves no report at all; a report that does not parse, or holds another
//! campaign's, another shard's or an incomplete set of runs, counts as corrupt and is run
//! again.

use crate::campaign::{CampaignConfig, CampaignReport, ConfigDifference, Shard};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// File name of a campaign directory's manifest.
pub const MANIFEST_FILE: &str = "campaign.manifest.json";
/// File name of a campaign's (or a shard's) report in its directory.
pub const REPORT_FILE: &str = "campaign.json";
/// The subdirectory of a campaign directory that holds the shards' directories.
pub const SHARDS_DIR: &str = "shards";

/// What a campaign directory records about its campaign: `campaign.manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignManifest {
    /// What defines the campaign's runs.
    pub config: CampaignConfig,
    /// Number of shards the runs are split into (round robin, see [`Shard`]), `1..=runs`.
    pub shards: u64,
}

/// Something is wrong with a campaign directory.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CampaignDirError {
    /// The shard count is out of `1..=runs`.
    #[error("invalid shard count {shards} for a campaign of {runs} runs: expected 1 to {runs}")]
    BadShardCount {
        /// The shard count asked for.
        shards: u64,
        /// The campaign's runs.
        runs: u64,
    },
    /// The directory holds no manifest.
    #[error("{dir} is not a campaign directory: it has no {MANIFEST_FILE} (written by `corridor campaign --jobs` and `corridor campaign submit`)")]
    NoManifest {
        /// The directory.
        dir: String,
    },
    /// The manifest cannot be read or parsed.
    #[error("{path}: {message}")]
    BadManifest {
        /// The manifest file.
        path: String,
        /// Why.
        message: String,
    },
    /// The directory holds results of a campaign with other parameters.
    #[error(
        "{dir} holds results of another campaign: its {what} is {recorded}, this campaign's is \
         {requested}; refusing to overwrite them: choose another directory, or rerun with the \
         recorded parameters to resume that campaign"
    )]
    OtherCampaign {
        /// The directory.
        dir: String,
        /// The differing parameter (`seed`, `runs`, `shards`, `backend`, …).
        what: &'static str,
        /// Its value in the directory's manifest.
        recorded: String,
        /// Its value in the campaign asked for.
        requested: String,
    },
}

impl CampaignManifest {
    /// The manifest of `config` split into `shards` shards.
    ///
    /// # Errors
    /// [`CampaignDirError::BadShardCount`] unless `1 <= shards <= config.runs`.
    pub fn new(config: CampaignConfig, shards: u64) -> Result<Self, CampaignDirError> {
        if shards == 0 || shards > config.runs {
            return Err(CampaignDirError::BadShardCount {
                shards,
                runs: config.runs,
            });
        }
        Ok(Self { config, shards })
    }

    /// Reads the manifest of campaign directory `dir`; `Ok(None)` when it has none.
    ///
    /// # Errors
    /// [`CampaignDirError::BadManifest`] for a manifest that cannot be read, does not parse or
    /// has a shard count out of range.
    pub fn read(dir: &Path) -> Result<Option<Self>, CampaignDirError> {
        let path = dir.join(MANIFEST_FILE);
        let bad = |message: String| CampaignDirError::BadManifest {
            path: path.display().to_string(),
            message,
        };
        let text = match std::fs::read_to_string(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(bad(e.to_string())),
            Ok(text) => text,
        };
        let manifest: Self = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        Self::new(manifest.config, manifest.shards)
            .map(Some)
            .map_err(|e| bad(e.to_string()))
    }

    /// Reads the manifest of `dir`, which must have one.
    ///
    /// # Errors
    /// [`CampaignDirError::NoManifest`], or as [`CampaignManifest::read`].
    pub fn read_required(dir: &Path) -> Result<Self, CampaignDirError> {
        Self::read(dir)?.ok_or_else(|| CampaignDirError::NoManifest {
            dir: dir.display().to_string(),
        })
    }

    /// The manifest as pretty JSON.
    ///
    /// # Errors
    /// The encoder's message (it cannot fail for finite data).
    pub fn to_json(&self) -> Result<String, String> {
        serde_json::to_string_pretty(self).map_err(|e| e.to_string())
    }

    /// The first parameter in which `other` differs from this manifest (the campaign's
    /// settings, then the shard count).
    pub fn first_difference(&self, other: &CampaignManifest) -> Option<ConfigDifference> {
        self.config.first_difference(&other.config).or_else(|| {
            (self.shards != other.shards).then(|| ConfigDifference {
                what: "shards",
                left: self.shards.to_string(),
                right: other.shards.to_string(),
            })
        })
    }

    /// Shard `index` of this campaign.
    pub fn shard(&self, index: u64) -> Shard {
        Shard {
            index,
            count: self.shards,
        }
    }

    /// The directory of shard `index`, relative to the campaign directory:
    /// `shards/shard-K-of-N`.
    pub fn shard_dir(&self, index: u64) -> PathBuf {
        Path::new(SHARDS_DIR).join(format!("shard-{index}-of-{}", self.shards))
    }

    /// Checks a shard report's text against this campaign: it parses, is this campaign's,
    /// is shard `index`, and holds exactly that shard's runs.
    pub fn check_shard(&self, index: u64, text: &str) -> ShardState {
        let corrupt = |reason: String| ShardState::Corrupt { reason };
        let report = match CampaignReport::from_json(text) {
            Ok(r) => r,
            Err(e) => return corrupt(format!("does not parse: {e}")),
        };
        if let Some(d) = self.config.first_difference(&report.config) {
            return corrupt(format!(
                "another campaign's: {} is {}, the manifest's {}",
                d.what, d.right, d.left
            ));
        }
        let expected = self.shard(index);
        if report.shard != Some(expected) {
            return corrupt(format!(
                "holds shard {}, not {index}/{}",
                report.shard.map_or_else(
                    || "none".to_string(),
                    |s| format!("{}/{}", s.index, s.count)
                ),
                self.shards
            ));
        }
        let runs = self.config.runs;
        let complete = report.results.len() as u64 == expected.len(runs)
            && report
                .results
                .iter()
                .map(|r| r.index)
                .eq(expected.indices(runs));
        if !complete {
            return corrupt(format!(
                "holds {} results, not the shard's {} runs",
                report.results.len(),
                expected.len(runs)
            ));
        }
        ShardState::Done
    }

    /// The state of every shard of this campaign in campaign directory `dir`.
    pub fn status(&self, dir: &Path) -> CampaignStatus {
        let shards = (0..self.shards)
            .map(|index| {
                let path = dir.join(self.shard_dir(index)).join(REPORT_FILE);
                let state = match std::fs::read_to_string(&path) {
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => ShardState::Missing,
                    Err(e) => ShardState::Corrupt {
                        reason: format!("cannot be read: {e}"),
                    },
                    Ok(text) => self.check_shard(index, &text),
                };
                ShardStatus { index, path, state }
            })
            .collect();
        CampaignStatus { shards }
    }

    /// Checks that this campaign may be written into `dir`, which may hold the manifest
    /// `recorded` (`None`: none). The same campaign resumes; another campaign is refused when
    /// the directory holds any of its results (a done shard or a merged report), since they
    /// would be overwritten.
    ///
    /// Returns what to tell the user when a recorded campaign without results is replaced
    /// (`None` otherwise).
    ///
    /// # Errors
    /// [`CampaignDirError::OtherCampaign`] naming the first differing parameter.
    pub fn check_against(
        &self,
        dir: &Path,
        recorded: Option<&CampaignManifest>,
    ) -> Result<Option<String>, CampaignDirError> {
        let other = |d: ConfigDifference| CampaignDirError::OtherCampaign {
            dir: dir.display().to_string(),
            what: d.what,
            recorded: d.left,
            requested: d.right,
        };
        let merged = read_report(&dir.join(REPORT_FILE));
        let Some(recorded) = recorded else {
            // No manifest: a merged report of another campaign is still the user's results.
            return match merged.and_then(|r| r.config.first_difference(&self.config)) {
                Some(d) => Err(other(d)),
                None => Ok(None),
            };
        };
        let Some(d) = recorded.first_difference(self) else {
            return Ok(None);
        };
        let done = recorded.status(dir).done().count();
        if done > 0 || merged.is_some() {
            return Err(other(d));
        }
        Ok(Some(format!(
            "{} recorded another campaign ({} {} there, {} now) without any finished shard; \
             starting this one instead",
            dir.display(),
            d.what,
            d.left,
            d.right
        )))
    }
}

/// The report in `path`, if there is one that parses.
fn read_report(path: &Path) -> Option<CampaignReport> {
    let text = std::fs::read_to_string(path).ok()?;
    CampaignReport::from_json(&text).ok()
}

/// The state of one shard's report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShardState {
    /// The report is there and holds this shard's runs of this campaign.
    Done,
    /// There is no report (the shard has not run, or was killed before it finished).
    Missing,
    /// There is a report, but it cannot be used (says why); the shard is run again.
    Corrupt {
        /// What is wrong with it.
        reason: String,
    },
}

/// One shard of a campaign directory, with its state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShardStatus {
    /// The shard's index (`0..shards`).
    pub index: u64,
    /// Its report's path.
    pub path: PathBuf,
    /// Its state.
    pub state: ShardState,
}

/// The state of every shard of a campaign directory, by index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CampaignStatus {
    /// One entry per shard, by index.
    pub shards: Vec<ShardStatus>,
}

impl CampaignStatus {
    /// The shards that are done.
    pub fn done(&self) -> impl Iterator<Item = &ShardStatus> {
        self.shards.iter().filter(|s| s.state == ShardState::Done)
    }

    /// The shards that are missing.
    pub fn missing(&self) -> impl Iterator<Item = &ShardStatus> {
        self.shards
            .iter()
            .filter(|s| s.state == ShardState::Missing)
    }

    /// The shards whose report is corrupt.
    pub fn corrupt(&self) -> impl Iterator<Item = &ShardStatus> {
        self.shards
            .iter()
            .filter(|s| matches!(s.state, ShardState::Corrupt { .. }))
    }

    /// The indices of the shards still to run (missing or corrupt), in order.
    pub fn pending(&self) -> Vec<u64> {
        self.shards
            .iter()
            .filter(|s| s.state != ShardState::Done)
            .map(|s| s.index)
            .collect()
    }

    /// Whether every shard is done.
    pub fn is_complete(&self) -> bool {
        self.shards.iter().all(|s| s.state == ShardState::Done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::run_campaign;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "corridor-campaign-dir-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn config() -> CampaignConfig {
        CampaignConfig::new(5, 3, "sqp-rti").with_max_duration(0.15)
    }

    fn write_shard(dir: &Path, m: &CampaignManifest, k: u64) -> String {
        let report = run_campaign(&m.config, Some(m.shard(k)), &mut |_, _| {}).unwrap();
        let json = report.to_json().unwrap();
        let path = dir.join(m.shard_dir(k)).join(REPORT_FILE);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &json).unwrap();
        json
    }

    #[test]
    fn shard_counts_out_of_range_are_refused() {
        assert!(CampaignManifest::new(config(), 0).is_err());
        assert!(CampaignManifest::new(config(), 4).is_err());
        assert!(CampaignManifest::new(config(), 3).is_ok());
    }

    #[test]
    fn shards_are_done_missing_or_corrupt() {
        let dir = scratch("states");
        let m = CampaignManifest::new(config(), 2).unwrap();
        assert_eq!(m.status(&dir).pending(), [0, 1]);
        let json = write_shard(&dir, &m, 0);
        let status = m.status(&dir);
        assert_eq!(status.pending(), [1]);
        assert_eq!(status.done().count(), 1);
        assert!(!status.is_complete());
        // A truncated report, another shard's report, and another campaign's are corrupt.
        let path = dir.join(m.shard_dir(1)).join(REPORT_FILE);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &json[..json.len() / 2]).unwrap();
        assert!(matches!(
            &m.status(&dir).shards[1].state,
            ShardState::Corrupt { reason } if reason.contains("does not parse")
        ));
        std::fs::write(&path, &json).unwrap();
        assert!(matches!(
            &m.status(&dir).shards[1].state,
            ShardState::Corrupt { reason } if reason.contains("shard 0/2")
        ));
        let other = CampaignManifest::new(
            CampaignConfig {
                seed: 6,
                ..config()
            },
            2,
        )
        .unwrap();
        assert!(matches!(
            other.check_shard(0, &json),
            ShardState::Corrupt { reason } if reason.contains("seed")
        ));
        write_shard(&dir, &m, 1);
        assert!(m.status(&dir).is_complete());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn another_campaign_is_refused_only_over_results() {
        let dir = scratch("other");
        let m = CampaignManifest::new(config(), 2).unwrap();
        assert_eq!(m.check_against(&dir, None).unwrap(), None);
        assert_eq!(m.check_against(&dir, Some(&m)).unwrap(), None);
        let more_shards = CampaignManifest::new(config(), 3).unwrap();
        // Nothing finished yet: the recorded campaign is replaced, with a note.
        let note = more_shards.check_against(&dir, Some(&m)).unwrap();
        assert!(note.is_some_and(|n| n.contains("shards")));
        write_shard(&dir, &m, 1);
        let err = more_shards.check_against(&dir, Some(&m)).unwrap_err();
        assert!(matches!(
            &err,
            CampaignDirError::OtherCampaign { what: "shards", recorded, requested, .. }
                if recorded == "2" && requested == "3"
        ));
        assert!(err.to_string().contains("shards is 2"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn manifests_round_trip_and_bad_ones_are_named() {
        let dir = scratch("manifest");
        assert!(CampaignManifest::read(&dir).unwrap().is_none());
        assert!(CampaignManifest::read_required(&dir)
            .unwrap_err()
            .to_string()
            .contains(MANIFEST_FILE));
        let m = CampaignManifest::new(config(), 3).unwrap();
        std::fs::write(dir.join(MANIFEST_FILE), m.to_json().unwrap()).unwrap();
        assert_eq!(CampaignManifest::read(&dir).unwrap(), Some(m));
        std::fs::write(dir.join(MANIFEST_FILE), "{").unwrap();
        assert!(matches!(
            CampaignManifest::read(&dir),
            Err(CampaignDirError::BadManifest { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
