"""rovnav usbl: a Water Linked Underwater GPS topside on its HTTP API, published as UsblFix."""
