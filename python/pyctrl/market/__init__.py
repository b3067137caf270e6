# SPDX-License-Identifier: BSD-3-Clause
"""The market-based multi-agent system of the neighbourhood (paper, "Market-based multi-agent system").

One :class:`DeviceAgent` per DHW tank turns its tank's state into a bidding
curve; the :class:`BusinessAgent` aggregates the curves, finds the
equilibrium priority for a target power and broadcasts it; each device agent
evaluates its own curve at that priority.  The five steps of the paper's
Figure 2 are the messages of :mod:`pyctrl.market.messages`, collected per
round in a :class:`~pyctrl.market.messages.MarketRound`.
"""
from .agents import BusinessAgent, DeviceAgent, breakpoint, run_round
from .messages import Bid, Broadcast, Consumption, Equilibrium, MarketRound, SetPoint

__all__ = ["BusinessAgent", "DeviceAgent", "breakpoint", "run_round", "Bid", "Broadcast",
           "Consumption", "Equilibrium", "MarketRound", "SetPoint"]
