"""rovnav dvl: a Water Linked DVL A50/A125 on its TCP JSON API, published as DvlVelocity."""
