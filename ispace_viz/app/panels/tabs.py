"""The GUI panel's four tabs: Live, Learn & replay, Lab, Walkers.

One sandbox has about thirty controls; in one column they were four and a half screens long, so a
result (the Map's status, the Timeline after Learn) landed screens away from the button that made
it. Each feature now builds its folders inside its own tab: the live sandbox's folders in
**Live**, Learn & replay in **Learn & replay**, Map / Compare / Export in **Lab**, the walkers'
folder in **Walkers**. A tab is a container: ``with tabs.lab: gui.add_folder(...)``.
"""

from __future__ import annotations

import viser

#: (attribute, tab label), in the order the tabs show (no icons: the four labels fit in one row).
TAB_SPECS: tuple[tuple[str, str], ...] = (
    ("live", "Live"),
    ("learn", "Learn & replay"),
    ("lab", "Lab"),
    ("walkers", "Walkers"),
)


class Tabs:
    """The tab group at the top of one session's GUI panel.

    Args:
        gui: the session's GUI API (the server's, or one client's).

    Attributes:
        group: the viser tab group.
        live, learn, lab, walkers: the tabs (each a context for adding GUI elements).
    """

    live: viser.GuiTabHandle
    learn: viser.GuiTabHandle
    lab: viser.GuiTabHandle
    walkers: viser.GuiTabHandle

    def __init__(self, gui: viser.GuiApi) -> None:
        self.group = gui.add_tab_group()
        for attr, label in TAB_SPECS:
            setattr(self, attr, self.group.add_tab(label))

    @staticmethod
    def labels() -> tuple[str, ...]:
        """The tab labels, in order (what a browser shows and a test clicks)."""
        return tuple(label for _, label in TAB_SPECS)
