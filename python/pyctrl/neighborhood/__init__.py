# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood case study: 33 dwellings with heat pumps, DHW tanks and PV on the IEEE 34-node LV feeder."""
