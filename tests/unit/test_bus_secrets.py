"""Credentials files, the secrets tool and the secured router's access control, without a bus."""

from __future__ import annotations

import json
import stat

import pytest

from services import SERVICE_NAMES
from shared.bus.credentials import read_credentials
from shared.bus.secrets import DICTIONARY, credentials_file, ensure_secrets, identities
from shared.config import REPO_ROOT
from shared.contract import message_type_for_key
from shared.errors import ConfigError

ACCESS_CONTROL = REPO_ROOT / "config" / "zenoh" / "router-secured.json5"


def test_every_service_and_the_observer_have_an_identity():
    names = identities(ACCESS_CONTROL)
    assert set(SERVICE_NAMES) - {"router"} <= set(names)
    assert "observer" in names


def test_each_identity_publishes_only_contract_keys_and_ik_alone_commands_the_robot():
    import zenoh

    config = zenoh.Config.from_file(str(ACCESS_CONTROL))
    acl = json.loads(config.get_json("access_control"))
    assert acl["enabled"] and acl["default_permission"] == "deny"
    rules = {rule["id"]: rule for rule in acl["rules"]}
    subjects = {subject["id"]: subject["usernames"] for subject in acl["subjects"]}
    publishes: dict[str, set[str]] = {}
    for policy in acl["policies"]:
        for rule_id in policy["rules"]:
            rule = rules[rule_id]
            if rule["permission"] == "allow" and "ingress" in rule["flows"] and "put" in rule["messages"]:
                for subject in policy["subjects"]:
                    for user in subjects[subject]:
                        publishes.setdefault(user, set()).update(rule["key_exprs"])
    for user, keys in publishes.items():
        for key in keys:
            if "/alive/" not in key and not key.endswith("event/*"):
                message_type_for_key(key.replace("*", "cell0", 1))  # a key of the contract
    commanders = {user for user, keys in publishes.items() if "handover/*/robot/command" in keys}
    assert commanders == {"ik", "chain"}  # chain: ik in one process with the other stages
    assert "observer" not in publishes and "recorder" in publishes
    # the robot's state comes from the simulator or the driver of real arms in its place, nobody else
    assert {user for user, keys in publishes.items() if "handover/*/robot/state" in keys} == {"sim", "franka"}


def test_secrets_are_made_once_kept_and_rotated_on_request(tmp_path):
    folder = tmp_path / "secrets"
    first = ensure_secrets(folder, ["ik", "observer"])
    assert first.created == ["ik", "observer"]
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    ik = read_credentials(credentials_file(folder, "ik"))
    assert ik.user == "ik" and len(ik.password) >= 32 and "password" not in repr(ik)
    again = ensure_secrets(folder, ["ik", "observer"])
    assert again.kept == ["ik", "observer"] and read_credentials(credentials_file(folder, "ik")) == ik
    rotated = ensure_secrets(folder, ["ik", "observer"], rotate=["ik"])
    assert rotated.rotated == ["ik"] and read_credentials(credentials_file(folder, "ik")) != ik
    lines = (folder / DICTIONARY).read_text().split()
    assert lines == [read_credentials(credentials_file(folder, u)).line() for u in ("ik", "observer")]
    with pytest.raises(ConfigError, match="unknown identities intruder"):
        ensure_secrets(folder, ["ik"], rotate=["intruder"])


@pytest.mark.parametrize("text", ["", "ik", "ik:", ":pw", "ik:pw\nsim:pw", "i k:pw"])
def test_a_malformed_credentials_file_is_refused_with_its_name(tmp_path, text):
    path = tmp_path / "bad.cred"
    path.write_text(text)
    with pytest.raises(ConfigError, match="bad.cred"):
        read_credentials(path)


def test_a_missing_credentials_file_says_how_to_make_one(tmp_path):
    with pytest.raises(ConfigError, match="handover secrets"):
        read_credentials(tmp_path / "nope.cred")


def test_the_secured_router_refuses_a_configuration_without_access_control(tmp_path):
    from services.router import RouterConfig, _zenoh_config

    users = tmp_path / "users.txt"
    users.write_text("ik:pw\n")
    open_file = RouterConfig(secured_zenoh_config="zenoh/router.json5")
    with pytest.raises(ConfigError, match="must enable access_control"):
        _zenoh_config(open_file, str(REPO_ROOT / "config"), "tcp/127.0.0.1:7447", str(users))
    with pytest.raises(ConfigError, match="not found"):
        _zenoh_config(RouterConfig(), str(REPO_ROOT / "config"), "tcp/127.0.0.1:7447", str(tmp_path / "none"))
