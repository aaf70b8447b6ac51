# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The estimators: the compiled kernel, its parameters, the per-sample stream, input checks."""
