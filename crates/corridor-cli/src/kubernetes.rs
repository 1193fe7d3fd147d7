//! Kubernetes: the manifests of `corridor campaign submit --engine kubernetes` — an Indexed
//! Job whose completion index i runs the i-th shard still to run, and a merge Job — written,
//! not applied.
//!
//! Assumptions, stated in the manifests too: the image has `corridor` on its PATH and
//! `/bin/sh`; a PersistentVolumeClaim holds the campaign directory (its manifest included)
//! and is mounted at [`MOUNT`] in every pod (`ReadWriteMany` when pods may land on several
//! nodes).

use crate::slurm::shell_quote;
use corridor_experiments::campaign_dir::{CampaignManifest, SHARDS_DIR};
use std::fmt::Write as _;

/// File name of the shards' Indexed Job in the campaign directory.
pub(crate) const SHARDS_JOB: &str = "campaign-job.yaml";
/// File name of the merge Job in the campaign directory.
pub(crate) const MERGE_JOB: &str = "merge-job.yaml";
/// Where the campaign directory is mounted in the pods.
pub(crate) const MOUNT: &str = "/campaign";

/// The manifests of one submission.
pub(crate) struct KubernetesJobs<'a> {
    /// The campaign.
    pub manifest: &'a CampaignManifest,
    /// The options that define the campaign's runs.
    pub args: &'a [String],
    /// The shards to run; completion index i runs `pending[i]`.
    pub pending: &'a [u64],
    /// The container image.
    pub image: &'a str,
    /// The PersistentVolumeClaim holding the campaign directory.
    pub volume_claim: &'a str,
}

/// `text` as a YAML scalar (a JSON string is one).
fn yaml_string(text: &str) -> String {
    serde_json::Value::String(text.to_string()).to_string()
}

impl KubernetesJobs<'_> {
    /// The Indexed Job's name.
    pub(crate) fn shards_name(&self) -> String {
        format!("corridor-shards-{}", self.manifest.config.seed)
    }

    /// The merge Job's name.
    pub(crate) fn merge_name(&self) -> String {
        format!("corridor-merge-{}", self.manifest.config.seed)
    }

    /// A Job of `completions` pods running `script` with `/bin/sh -c`.
    fn job(&self, name: &str, completions: Option<usize>, script: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Written by `corridor campaign submit --engine kubernetes` (campaign seed {}, {} \
             runs, {} shards).\n# Assumes: the image has `corridor` on its PATH and /bin/sh; \
             the PersistentVolumeClaim\n# {} holds the campaign directory (with its \
             campaign.manifest.json), mounted at {MOUNT}\n# (ReadWriteMany when the pods may \
             land on several nodes).",
            self.manifest.config.seed,
            self.manifest.config.runs,
            self.manifest.shards,
            yaml_string(self.volume_claim)
        );
        let _ = writeln!(
            s,
            "apiVersion: batch/v1\nkind: Job\nmetadata:\n  name: {name}"
        );
        s.push_str("spec:\n");
        if let Some(n) = completions {
            let _ = writeln!(
                s,
                "  completionMode: Indexed\n  completions: {n}\n  parallelism: {n}"
            );
        }
        let lines = [
            "  backoffLimit: 3".to_string(),
            "  template:".to_string(),
            "    spec:".to_string(),
            "      restartPolicy: Never".to_string(),
            "      containers:".to_string(),
            "        - name: corridor".to_string(),
            format!("          image: {}", yaml_string(self.image)),
            format!(
                "          command: [\"/bin/sh\", \"-c\", {}]",
                yaml_string(script)
            ),
            "          volumeMounts:".to_string(),
            "            - name: campaign".to_string(),
            format!("              mountPath: {MOUNT}"),
            "      volumes:".to_string(),
            "        - name: campaign".to_string(),
            "          persistentVolumeClaim:".to_string(),
            format!("            claimName: {}", yaml_string(self.volume_claim)),
        ];
        for line in lines {
            let _ = writeln!(s, "{line}");
        }
        s
    }

    /// `campaign-job.yaml`: completion index i runs shard `pending[i]`.
    pub(crate) fn shards_job(&self) -> String {
        let n = self.manifest.shards;
        let pending: Vec<String> = self.pending.iter().map(u64::to_string).collect();
        let args: Vec<String> = self.args.iter().map(|a| shell_quote(a)).collect();
        let script = format!(
            "set -- {}; shift \"$JOB_COMPLETION_INDEX\"; k=\"$1\"; status=0; corridor campaign {} \
             --shard \"$k/{n}\" --out \"{MOUNT}/{SHARDS_DIR}/shard-$k-of-{n}\" || status=$?; \
             if [ \"$status\" -eq 3 ]; then status=0; fi; exit \"$status\"",
            pending.join(" "),
            args.join(" ")
        );
        self.job(&self.shards_name(), Some(self.pending.len()), &script)
    }

    /// `merge-job.yaml`: merges the shards into the campaign directory's `campaign.json`.
    pub(crate) fn merge_job(&self) -> String {
        let script = format!("exec corridor campaign merge {MOUNT} --out {MOUNT}");
        self.job(&self.merge_name(), None, &script)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_experiments::campaign::CampaignConfig;

    #[test]
    fn the_indexed_job_maps_completion_indices_to_pending_shards() {
        let manifest = CampaignManifest::new(CampaignConfig::new(7, 20, "sqp"), 4).unwrap();
        let args = ["--runs".to_string(), "20".to_string()];
        let jobs = KubernetesJobs {
            manifest: &manifest,
            args: &args,
            pending: &[1, 3],
            image: "registry.example/corridor:1",
            volume_claim: "results",
        };
        let yaml = jobs.shards_job();
        for line in [
            "completionMode: Indexed",
            "completions: 2",
            "set -- 1 3; shift",
            "claimName: \"results\"",
            "image: \"registry.example/corridor:1\"",
            "mountPath: /campaign",
        ] {
            assert!(yaml.contains(line), "{line} not in\n{yaml}");
        }
        let merge = jobs.merge_job();
        assert!(
            merge.contains("campaign merge /campaign --out /campaign"),
            "{merge}"
        );
        assert!(!merge.contains("Indexed"), "{merge}");
    }
}
