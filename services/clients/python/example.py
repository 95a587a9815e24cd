#!/usr/bin/env python3
"""Prints ten seconds of omega from omegad at 10 messages per second.

    python3 example.py [SOCKET]

With the simulated daemon of the README (packaging/scripts/run-sim.sh), pass
the socket it prints, or set OMEGAD_SOCKET.
"""

import sys

import omegad_client


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else None
    try:
        with omegad_client.Client(path) as client:
            status = client.status()
            print("omegad %s, %s sensors, %.1f pairs/s" % (
                status["release"], status["source"], status["sampling"]["measured_rate_hz"]))
            for message in client.watch(rate_hz=10, count=100):
                if "omega" not in message:
                    print("%s  no estimate (%s)" % (message["time"], " ".join(message["flags"])))
                    continue
                print("%s  omega %+8.2f deg/s  sigma %.2f deg/s  %s" % (
                    message["time"], client.degrees(message["omega"]),
                    client.degrees(message.get("sigma", float("nan"))),
                    " ".join(message["flags"])))
    except omegad_client.OmegadError as error:
        print(error, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
