# Table 3 "w/o similarity-based core set": KMeans (k=2) over description text embeddings.
extends: paper.yaml
rcj:
  grouping: kmeans
