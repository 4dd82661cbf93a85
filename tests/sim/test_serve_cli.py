"""``rigbridge sim serve`` as another program uses it: a subprocess whose first line of stdout
says where to connect, a dynamixel-sdk client on the other end, SIGTERM to stop it."""

from __future__ import annotations

import argparse
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from dynamixel_sdk import COMM_RX_TIMEOUT, COMM_SUCCESS, PacketHandler, PortHandler

from rigbridge.cli.sim import add_arguments
from rigbridge.servo.ports import UrlPortHandler

from .wire import ADDR_PRESENT_POSITION, BAUD, XL430_MODEL_NUMBER

SERVE = [sys.executable, "-m", "rigbridge", "sim", "serve"]
AX12A_MODEL_NUMBER = 12
ph2, ph1 = PacketHandler(2.0), PacketHandler(1.0)


class Server:
    """A running ``rigbridge sim serve``; ``where`` is its first line of stdout."""

    def __init__(self, *args: str):
        self.proc = subprocess.Popen([*SERVE, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.where = self.readline()

    def readline(self, timeout_s: float = 15.0) -> str:
        line: list[str] = []
        reader = threading.Thread(target=lambda: line.append(self.proc.stdout.readline()), daemon=True)
        reader.start()
        reader.join(timeout_s)
        if not line or not line[0]:
            self.proc.kill()
            _, err = self.proc.communicate(timeout=5)
            pytest.fail(f"no line from {' '.join(self.proc.args)} within {timeout_s} s; stderr: {err}")
        return line[0].rstrip("\n")

    def terminate(self) -> float:
        """SIGTERM; how long it took to exit (fails past 5 s)."""
        started = time.monotonic()
        self.proc.send_signal(signal.SIGTERM)
        self.proc.wait(timeout=5)
        return time.monotonic() - started

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=5)
        for stream in (self.proc.stdout, self.proc.stderr):
            stream.close()


@pytest.fixture
def serve():
    started: list[Server] = []

    def start(*args: str) -> Server:
        started.append(Server(*args))
        return started[-1]

    yield start
    for server in started:
        server.kill()


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*SERVE, *args], capture_output=True, text=True, timeout=30)


def open_port(port: PortHandler, baud: int = BAUD) -> PortHandler:
    assert port.openPort() and port.setBaudRate(baud)
    return port


# ---- serving ------------------------------------------------------------------------------


def test_first_line_is_the_pty_path_of_the_knee_rig(serve):
    server = serve()
    path = server.where
    assert path.startswith("/dev/") and stat.S_ISCHR(os.stat(path).st_mode), path
    port = open_port(PortHandler(path))  # the stock PortHandler, as any SDK program has it
    for dxl_id in (1, 2, 3):
        assert ph2.ping(port, dxl_id) == (XL430_MODEL_NUMBER, COMM_SUCCESS, 0)
    assert ph2.read4ByteTxRx(port, 1, ADDR_PRESENT_POSITION) == (2048, COMM_SUCCESS, 0)  # knee.toml
    port.closePort()
    assert server.terminate() < 3.0
    assert server.proc.returncode == 0


def test_sigterm_right_after_the_first_line_still_exits_cleanly(serve):
    server = serve()  # a script that only wanted to know the path, and stops the server at once
    server.terminate()
    assert server.proc.returncode == 0


def test_tcp_prints_host_and_port_first(serve):
    server = serve("--tcp", "127.0.0.1:0")
    host, _, port_number = server.where.rpartition(":")
    assert host == "127.0.0.1" and int(port_number) > 0, server.where
    port = open_port(UrlPortHandler(f"socket://{server.where}"))
    for dxl_id in (1, 2, 3):
        assert ph2.ping(port, dxl_id) == (XL430_MODEL_NUMBER, COMM_SUCCESS, 0)
    port.closePort()
    server.terminate()
    assert server.proc.returncode == 0


def test_servo_options_give_those_servos(serve):
    # The AX-12A's table has 57600 (Baud Rate 34; exactly 2,000,000 / 35 = 57,143 bps on the wire).
    server = serve("--servo", "xl430-w250:1,2", "--servo", "ax-12a:3", "--baud", "57600")
    port = open_port(PortHandler(server.where))
    assert ph2.ping(port, 1) == (XL430_MODEL_NUMBER, COMM_SUCCESS, 0)
    assert ph2.ping(port, 2) == (XL430_MODEL_NUMBER, COMM_SUCCESS, 0)
    assert ph1.ping(port, 3) == (AX12A_MODEL_NUMBER, COMM_SUCCESS, 0)
    assert ph2.ping(port, 3)[1] == COMM_RX_TIMEOUT  # no Protocol 2.0 servo has id 3
    assert ph1.ping(port, 1)[1] == COMM_RX_TIMEOUT  # nor a Protocol 1.0 one id 1
    assert ph1.read1ByteTxRx(port, 3, 4) == (34, COMM_SUCCESS, 0)  # Baud Rate(4)
    port.closePort()
    server.terminate()
    assert server.proc.returncode == 0


def test_servo_baud_is_the_rate_they_answer_at(serve):
    server = serve("--servo", "xl430-w250:7", "--baud", "1000000")
    port = open_port(PortHandler(server.where))
    assert ph2.ping(port, 7)[1] == COMM_RX_TIMEOUT  # the client at 57600
    assert port.setBaudRate(1_000_000)
    assert ph2.ping(port, 7) == (XL430_MODEL_NUMBER, COMM_SUCCESS, 0)
    port.closePort()


def test_wire_timing_is_accepted_and_honoured(serve):
    server = serve("--wire-timing")
    assert "wire timing" in [server.readline() for _ in range(4)][-1]  # three servos, then "ready"
    port = open_port(PortHandler(server.where))
    started = time.perf_counter()
    assert ph2.read4ByteTxRx(port, 1, ADDR_PRESENT_POSITION)[1] == COMM_SUCCESS
    elapsed = time.perf_counter() - started
    # Read request 14 bytes, status 15 bytes, 10 bits each at 57600, after Return Delay Time 500 us.
    assert elapsed >= (14 + 15) * 10 / 57600 + 500e-6
    port.closePort()


# ---- help and errors ----------------------------------------------------------------------


def test_help_documents_every_option():
    result = run("--help")
    assert result.returncode == 0
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    options = [a for a in parser._actions if a.option_strings and a.dest != "help"]
    assert {o for a in options for o in a.option_strings} >= {"--rig", "--servo", "--baud", "--tcp", "--pty",
                                                              "--wire-timing"}
    for action in options:
        assert action.help and action.help != argparse.SUPPRESS, action.option_strings
        for option in action.option_strings:
            assert option in result.stdout


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    return lines[0]


def test_unknown_servo_model_is_one_line():
    result = run("--servo", "nosuch:1")
    assert result.returncode != 0
    assert "nosuch" in one_line(result.stderr)
    assert result.stdout == ""  # no path: nothing to connect to


def test_a_baud_rate_the_servo_does_not_have_is_one_line():
    result = run("--servo", "xl430-w250:1", "--baud", "12345")
    assert result.returncode != 0
    assert "12345" in one_line(result.stderr)
    assert result.stdout == ""


@pytest.mark.parametrize("servos", [["xl430-w250:1,1"], ["xl430-w250:1", "--servo", "xm430-w350:1"]])
def test_two_servos_with_one_id_are_one_line(servos):
    """Both would answer every packet to that id at once (a rig file with two is refused too)."""
    result = run("--servo", *servos)
    assert result.returncode != 0
    assert "a second Protocol 2.0 servo with id 1" in one_line(result.stderr)
    assert result.stdout == ""


def test_a_bad_tcp_address_is_one_line():
    result = run("--tcp", "localhost:notaport")
    assert result.returncode != 0
    assert "localhost:notaport" in one_line(result.stderr)


BROKEN_RIGS = {
    "not_toml": 'format_version = "1.0\n',
    "no_id": 'format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\n',
    "unknown_model": 'format_version = "1.0"\n[[servo]]\nmodel = "XL999"\nid = 1\n',
    "unknown_fault": 'format_version = "1.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n'
                     '[servo.faults]\nexplode = true\n',
    "newer_format": 'format_version = "2.0"\n[[servo]]\nmodel = "XL430-W250-T"\nid = 1\n',
    "no_servo": 'format_version = "1.0"\n',
}


@pytest.mark.parametrize("name", sorted(BROKEN_RIGS))
def test_a_broken_rig_file_exits_2_naming_the_file(tmp_path: Path, name: str):
    rig = tmp_path / f"{name}.toml"
    rig.write_text(BROKEN_RIGS[name])
    result = run("--rig", str(rig))
    assert result.returncode == 2, result.stderr
    assert str(rig) in one_line(result.stderr)
    assert result.stdout == ""


def test_a_missing_rig_file_exits_2_naming_it(tmp_path: Path):
    rig = tmp_path / "nowhere.toml"
    result = run("--rig", str(rig))
    assert result.returncode == 2
    assert str(rig) in one_line(result.stderr)
