#!/usr/bin/python3
"""Reference values for the Bessel low-pass tests (tests/filter/bessel_test.cpp).

Regenerate from the repository root with exactly:

    /usr/bin/python3 tests/data/filter/make_bessel_reference.py tests/data/filter/bessel_sos_reference.json

The committed JSON was produced with SciPy 1.10.1 and NumPy 1.24.2 (Debian 12). The test reads
only the JSON; Python is not needed to build or run the tests. Rerunning can change the last bit
of a few sosfreqz magnitudes, far inside the tests' tolerances.

Contents:
  designs:   scipy.signal.bessel(N, fc, btype='low', norm='phase', output='sos', fs=fs) for a
             table of cases, each with |H| at the cut-off (sosfreqz) and the group delay at DC
             in seconds (sum of the sections' scipy.signal.group_delay at w = 0, over fs).
  responses: scipy.signal.sosfilt of the first samples of an impulse, a unit step and a
             fixed pseudo-random sequence, from rest.
  steady:    sosfilt started from sosfilt_zi(sos) * x0 on an input that holds x0 (gravity)
             and then steps, so a steady-state start can be checked sample by sample.
"""

import json
import re
import sys
import warnings

import numpy as np
import scipy
import scipy.signal as sig

GRAVITY = 9.80665
RESPONSE_LENGTH = 50


def design_cases():
    cases = []
    # The article's cut-off at its rate and at the 1 kHz this project samples at.
    for fs in (100.0, 1000.0):
        for order in range(1, 9):
            cases.append((order, 10.0, fs))
    # Near Nyquist, where pre-warping matters most and poles approach z = -1.
    for order in range(1, 9):
        cases.append((order, 49.0, 100.0))
    for order in (1, 2, 3, 5, 8):
        cases.append((order, 499.5, 1000.0))
    # Near fs/4, where sections can have a1 close to zero.
    for order in (2, 4, 7):
        cases.append((order, 25.0, 100.0))
    # Low cut-offs (poles crowd z = 1) and rates that are not round numbers.
    for order in (1, 4, 6, 8):
        cases.append((order, 1.0, 1000.0))
    for order in (3, 8):
        cases.append((order, 0.05, 1000.0))
    for order in (2, 5, 8):
        cases.append((order, 7.3, 333.3))
    for order in (1, 6):
        cases.append((order, 100.0, 4000.0))
    return cases


def dc_group_delay_s(sos, fs):
    # Group delay adds up over cascaded sections; per section the polynomials
    # stay well conditioned, unlike the expanded order-N transfer function.
    samples = 0.0
    for section in sos:
        with warnings.catch_warnings():
            # For very low cut-offs group_delay warns that 1 + a1 + a2 is small;
            # it is small but exact enough (checked against the closed form).
            warnings.simplefilter('ignore', UserWarning)
            _, gd = sig.group_delay((section[:3], section[3:]), w=[0.0], fs=fs)
        samples += gd[0]
    return samples / fs


def design_entry(order, fc, fs):
    sos = sig.bessel(order, fc, btype='low', norm='phase', output='sos', fs=fs)
    _, h = sig.sosfreqz(sos, worN=[fc], fs=fs)
    return {
        'order': order,
        'cutoff_hz': fc,
        'sample_rate_hz': fs,
        'sos': [[float(v) for v in row] for row in sos],
        'magnitude_at_cutoff': float(abs(h[0])),
        'group_delay_dc_s': float(dc_group_delay_s(sos, fs)),
    }


def response_entry(order, fc, fs):
    sos = sig.bessel(order, fc, btype='low', norm='phase', output='sos', fs=fs)
    impulse = np.zeros(RESPONSE_LENGTH)
    impulse[0] = 1.0
    step = np.ones(RESPONSE_LENGTH)
    noise = np.random.default_rng(20160512).uniform(-1.0, 1.0, RESPONSE_LENGTH)
    inputs = {'impulse': impulse, 'step': step, 'noise': noise}
    entry = {'order': order, 'cutoff_hz': fc, 'sample_rate_hz': fs, 'signals': []}
    for name, x in inputs.items():
        entry['signals'].append({
            'name': name,
            'input': [float(v) for v in x],
            'output': [float(v) for v in sig.sosfilt(sos, x)],
        })
    return entry


def steady_entry(order, fc, fs):
    sos = sig.bessel(order, fc, btype='low', norm='phase', output='sos', fs=fs)
    x = np.full(RESPONSE_LENGTH, GRAVITY)
    x[10:] = GRAVITY + 1.0
    y, _ = sig.sosfilt(sos, x, zi=sig.sosfilt_zi(sos) * x[0])
    return {
        'order': order,
        'cutoff_hz': fc,
        'sample_rate_hz': fs,
        'x0': GRAVITY,
        'input': [float(v) for v in x],
        'output': [float(v) for v in y],
    }


def main():
    if len(sys.argv) != 2:
        sys.exit('usage: make_bessel_reference.py OUTPUT.json')
    response_cases = [(4, 10.0, 100.0), (8, 10.0, 1000.0), (3, 49.0, 100.0), (1, 10.0, 100.0)]
    data = {
        'generator': 'tests/data/filter/make_bessel_reference.py',
        'scipy_version': scipy.__version__,
        'numpy_version': np.__version__,
        'designs': [design_entry(*c) for c in design_cases()],
        'responses': [response_entry(*c) for c in response_cases],
        'steady': [steady_entry(*c) for c in [(4, 10.0, 100.0), (8, 10.0, 1000.0), (5, 49.0, 100.0)]],
    }
    text = json.dumps(data, indent=1)
    # One line per list of numbers keeps the file readable and diffs small.
    text = re.sub(r'\[([^\[\]]*)\]', lambda m: '[' + ' '.join(m.group(1).split()) + ']', text)
    with open(sys.argv[1], 'w', encoding='ascii') as out:
        out.write(text + '\n')


if __name__ == '__main__':
    main()
