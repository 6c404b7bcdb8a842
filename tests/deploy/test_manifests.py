"""Offline checks of the Kubernetes manifests in deploy/kubernetes.

Every manifest is validated against the Kubernetes OpenAPI schemas that
``kubernetes-validate`` ships, in strict mode (unknown fields are errors), and
then the properties the service relies on are checked on the parsed YAML.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import kubernetes_validate
import pytest
import yaml

MANIFEST_DIR = Path(__file__).resolve().parents[2] / "deploy" / "kubernetes"

# The oldest Kubernetes release still supported upstream that the validator ships
# schemas for; kubernetes-validate falls back to the nearest older schema set.
KUBERNETES_VERSION = "1.30.0"

APP_LABEL = {"app.kubernetes.io/name": "rotation-service"}


def load_documents(path: Path) -> list[dict[str, Any]]:
    with path.open(encoding="utf-8") as stream:
        return [document for document in yaml.safe_load_all(stream) if document]


def manifest_files() -> list[Path]:
    kustomization = MANIFEST_DIR / "kustomization.yaml"
    resources = load_documents(kustomization)[0]["resources"]
    return [MANIFEST_DIR / name for name in resources]


def all_resources() -> list[dict[str, Any]]:
    return [document for path in manifest_files() for document in load_documents(path)]


def the_resource(kind: str) -> dict[str, Any]:
    found = [resource for resource in all_resources() if resource["kind"] == kind]
    assert len(found) == 1, f"Expected exactly one {kind}, got {len(found)}"
    return found[0]


@pytest.fixture(scope="module")
def deployment() -> dict[str, Any]:
    return the_resource("Deployment")


@pytest.fixture(scope="module")
def container(deployment: dict[str, Any]) -> dict[str, Any]:
    containers = deployment["spec"]["template"]["spec"]["containers"]
    assert len(containers) == 1, f"Expected one container, got {len(containers)}"
    return containers[0]


# ------------------------------------------------------------ schema checks --


def test_kustomization_lists_every_manifest() -> None:
    listed = {path.name for path in manifest_files()}
    on_disk = {path.name for path in MANIFEST_DIR.glob("*.yaml")} - {"kustomization.yaml"}
    assert listed == on_disk


@pytest.mark.parametrize("path", manifest_files(), ids=lambda path: path.name)
def test_manifest_is_valid_in_strict_mode(path: Path) -> None:
    documents = load_documents(path)
    assert documents, f"Expected at least one resource in {path.name}"
    for document in documents:
        # SchemaNotFoundError (an unknown kind or apiVersion) fails the test too.
        kubernetes_validate.validate(document, KUBERNETES_VERSION, strict=True)


def test_strict_validation_rejects_an_unknown_field(deployment: dict[str, Any]) -> None:
    misspelled = copy.deepcopy(deployment)
    misspelled["spec"]["replica"] = misspelled["spec"].pop("replicas")
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(misspelled, KUBERNETES_VERSION, strict=True)


# -------------------------------------------------------- property checks --


def test_deployment_runs_at_least_two_replicas(deployment: dict[str, Any]) -> None:
    assert deployment["spec"]["replicas"] >= 2


def test_selectors_match_the_pod_labels(deployment: dict[str, Any]) -> None:
    pod_labels = deployment["spec"]["template"]["metadata"]["labels"]
    selectors = {
        "Deployment": deployment["spec"]["selector"]["matchLabels"],
        "Service": the_resource("Service")["spec"]["selector"],
        "PodDisruptionBudget": the_resource("PodDisruptionBudget")["spec"]["selector"]["matchLabels"],
    }
    for kind, selector in selectors.items():
        assert selector == APP_LABEL, f"Expected the {kind} to select {APP_LABEL}, got {selector}"
        assert selector.items() <= pod_labels.items(), f"Expected the {kind} selector to match the pod labels"


def test_probes_use_the_health_endpoints(container: dict[str, Any]) -> None:
    port_names = {port["name"] for port in container["ports"]}
    assert container["readinessProbe"]["httpGet"]["path"] == "/readyz"
    assert container["livenessProbe"]["httpGet"]["path"] == "/healthz"
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        if probe in container:
            assert container[probe]["httpGet"]["port"] in port_names, f"Expected {probe} to use a named port"


def test_container_listens_where_the_service_sends_traffic(container: dict[str, Any]) -> None:
    ports = {port["name"]: port["containerPort"] for port in container["ports"]}
    assert ports == {"http": 8000}
    service_ports = the_resource("Service")["spec"]["ports"]
    assert [port["targetPort"] for port in service_ports] == ["http"]


def test_resources_have_requests_and_limits(container: dict[str, Any]) -> None:
    for bound in ("requests", "limits"):
        assert set(container["resources"][bound]) >= {"cpu", "memory"}, f"Expected cpu and memory {bound}"


def test_security_context_is_locked_down(deployment: dict[str, Any], container: dict[str, Any]) -> None:
    pod_security = deployment["spec"]["template"]["spec"]["securityContext"]
    security = container["securityContext"]
    assert pod_security["runAsNonRoot"] is True
    assert pod_security["runAsUser"] != 0
    assert security["runAsNonRoot"] is True
    assert security["readOnlyRootFilesystem"] is True
    assert security["allowPrivilegeEscalation"] is False
    assert security["capabilities"]["drop"] == ["ALL"]
    assert "add" not in security["capabilities"]


def test_tmp_is_a_writable_empty_dir(deployment: dict[str, Any], container: dict[str, Any]) -> None:
    volumes = {volume["name"]: volume for volume in deployment["spec"]["template"]["spec"]["volumes"]}
    mounts = {mount["mountPath"]: mount["name"] for mount in container["volumeMounts"]}
    assert "/tmp" in mounts
    assert "emptyDir" in volumes[mounts["/tmp"]]


def test_settings_come_from_the_config_map(container: dict[str, Any]) -> None:
    config_map = the_resource("ConfigMap")
    references = [source["configMapRef"]["name"] for source in container["envFrom"]]
    assert references == [config_map["metadata"]["name"]]
    for key, value in config_map["data"].items():
        assert key.startswith("ROTATION_SERVICE_"), f"Expected a ROTATION_SERVICE_* key, got {key}"
        assert isinstance(value, str), f"Expected {key} to be a string, got {value!r}"


def test_config_map_is_accepted_by_the_service_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    from service.settings import Settings

    data = the_resource("ConfigMap")["data"]
    known = {f"ROTATION_SERVICE_{name.upper()}" for name in Settings.model_fields}
    assert set(data) <= known, f"Expected only known settings, got unknown {sorted(set(data) - known)}"
    for key in [key for key in os.environ if key.startswith("ROTATION_SERVICE_")]:
        monkeypatch.delenv(key)
    for key, value in data.items():
        monkeypatch.setenv(key, value)
    settings = Settings()
    assert settings.host == "0.0.0.0"
    assert settings.port == 8000


def test_termination_grace_period_covers_the_pre_stop_pause(deployment: dict[str, Any]) -> None:
    assert 10 <= deployment["spec"]["template"]["spec"]["terminationGracePeriodSeconds"] <= 120


def test_autoscaler_targets_the_deployment_on_cpu(deployment: dict[str, Any]) -> None:
    autoscaler = the_resource("HorizontalPodAutoscaler")
    assert autoscaler["apiVersion"] == "autoscaling/v2"
    assert autoscaler["spec"]["scaleTargetRef"] == {
        "apiVersion": deployment["apiVersion"],
        "kind": "Deployment",
        "name": deployment["metadata"]["name"],
    }
    assert 2 <= autoscaler["spec"]["minReplicas"] <= autoscaler["spec"]["maxReplicas"]
    metrics = [metric["resource"]["name"] for metric in autoscaler["spec"]["metrics"] if metric["type"] == "Resource"]
    assert "cpu" in metrics


def test_disruption_budget_leaves_a_pod_running(deployment: dict[str, Any]) -> None:
    budget = the_resource("PodDisruptionBudget")["spec"]
    assert 1 <= budget["minAvailable"] < deployment["spec"]["replicas"]
