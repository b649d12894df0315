"""The live sandbox's GUI folders and the parameter tables they are generated from."""
