# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The estimators, one module each: its parameters, state and compiled step (see ``common``)."""
