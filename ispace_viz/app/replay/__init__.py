"""Learn & replay: learning in the GUI, the side-by-side replay view, encounter replays."""
