#!/usr/bin/env python3
"""The Python client against the real omegad on simulated sensors.

    python_client_test.py OMEGAD_BINARY SOURCE_DIR
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

OMEGAD, SOURCE = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(SOURCE, "services", "clients", "python"))
import omegad_client  # noqa: E402


class PythonClient(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="omegad-python-")
        cls.socket = os.path.join(cls.dir, "omegad.sock")
        cls.log = open(os.path.join(cls.dir, "omegad.log"), "w")
        cls.daemon = subprocess.Popen(
            [OMEGAD, "--config", os.path.join(SOURCE, "config", "sim.toml"), "--socket",
             cls.socket, "--foreground"] + (["--allow-root"] if os.geteuid() == 0 else []),
            stdout=cls.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            try:
                with omegad_client.Client(cls.socket) as c:
                    c.get()
                    return
            except omegad_client.OmegadError:
                time.sleep(0.1)
        raise AssertionError("omegad did not start: " + open(cls.log.name).read())

    @classmethod
    def tearDownClass(cls):
        cls.daemon.send_signal(signal.SIGTERM)
        code = cls.daemon.wait(timeout=10)
        cls.log.close()
        shutil.rmtree(cls.dir)
        assert code == 0, "omegad exited with %d" % code

    def test_version_status_get(self):
        with omegad_client.Client(self.socket) as c:
            self.assertEqual(c.version["class"], "VERSION")
            self.assertEqual(c.version["proto"], 1)
            status = c.status()
            self.assertEqual(status["source"], "simulated")
            self.assertEqual(status["sampling"]["rate_hz"], 200)
            m = c.get()
            self.assertEqual(m["class"], "OMEGA")
            # Right after start-up the estimator may have no value yet: the
            # message then leaves omega out rather than send a made-up 0.
            deadline = time.monotonic() + 5
            while "omega" not in m and time.monotonic() < deadline:
                time.sleep(0.1)
                m = c.get()
            self.assertIn("omega", m)
            self.assertIn("simulated", m["flags"])
            self.assertLess(abs(c.degrees(m["omega"])), 150.0, "a 30 degree swing peaks at 73 deg/s")

    def test_watch_counts_and_rate(self):
        with omegad_client.Client(self.socket) as c:
            messages = list(c.watch(rate_hz=50, count=60))
            self.assertEqual(len(messages), 60)
            span = (messages[-1]["t_mono_ns"] - messages[0]["t_mono_ns"]) / 1e9
            self.assertAlmostEqual(59 / span, 50.0, delta=2.5)
            # After the generator closes, the connection is still usable.
            self.assertEqual(c.status()["class"], "STATUS")

    def test_errors_are_raised_with_the_daemons_words(self):
        with omegad_client.Client(self.socket) as c:
            with self.assertRaises(omegad_client.OmegadError) as caught:
                list(c.watch(rate_hz=100000, count=1))
            self.assertIn("rate_hz", str(caught.exception))

    def test_missing_daemon_is_explained(self):
        with self.assertRaises(omegad_client.ConnectError) as caught:
            omegad_client.Client(os.path.join(self.dir, "nobody.sock"))
        self.assertIn("no such file; is omegad running? systemctl status omegad",
                      str(caught.exception))


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
