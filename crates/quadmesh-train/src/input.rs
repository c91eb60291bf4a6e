//! Reading a mesh for a trained model: a pure-quad file as it is, any other polygon mesh
//! (a triangle mesh, say) converted to pure quads of about the size the model was trained
//! on, so that `quadmesh predict MODEL MESH` works on a triangle mesh straight away.
//!
//! # The conversion rule
//! A file whose faces are all quads is read as training reads it (`read_mesh`). Any other
//! valid polygon mesh is built as `quadmesh_ops::quadrangulate::read_polygon_mesh` builds it
//! (orientation repaired) from the same read of the file, and made pure-quad by quadmesh-ops'
//! triangle pairing ([`convert`] with [`Method::Pair`]: every triangle pair a quad, anything
//! left over split into quads). Then, when the model records the median edge count of its
//! training meshes ([`crate::ModelMeta::train_edges`], written by every training since it
//! was added), the result is brought to that size: split 1 -> 4 ([`split_to_quads`]) while
//! it has fewer than half as many edges (at most three times), and simplified to the
//! model's count when it has more than one and a half times as many. The SHREC'11 models
//! trained on pairing alone (500 edges) and on pairing then a 1 -> 4 split (2,000 edges)
//! thus each see a 500-face triangle mesh as their training data was made; a psb-quad model
//! (1,800 edges) sees a 20,000-face scan paired and simplified to 1,800 edges.

use std::path::Path;

use quadmesh_core::{BuildOptions, Mesh, MeshError, TopologyError, read_soup};
use quadmesh_ops::quadrangulate::{ConvertOptions, Method, convert, split_to_quads};

use crate::error::TrainError;

/// How a mesh that was not pure-quad was made one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Conversion {
    /// Faces of the file.
    pub input_faces: usize,
    /// Faces of the file that were not quads.
    pub input_non_quads: usize,
    /// The steps, in words (`triangle pairing, a 1->4 split`).
    pub steps: String,
    /// Edges of the pure-quad mesh the model reads.
    pub edges: usize,
}

impl std::fmt::Display for Conversion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "not pure-quad ({} of {} faces are not quads): converted to {} edges by {}",
            self.input_non_quads, self.input_faces, self.edges, self.steps
        )
    }
}

/// The mesh file `path` as a model with training meshes of about `train_edges` edges reads
/// it (see the module docs), and how it was converted if it was not pure-quad.
///
/// # Errors
/// The reading errors of `read_mesh` / `read_polygon_mesh`;
/// [`TrainError::Convert`] when the conversion fails.
pub fn read_for_model(
    path: &Path,
    train_edges: Option<usize>,
) -> Result<(Mesh, Option<Conversion>), TrainError> {
    // The file is read once; its soup is built as training builds it, or as a polygon mesh.
    let soup = read_soup(path)?;
    match Mesh::from_soup(&soup, &BuildOptions::default()) {
        Ok((mesh, _)) => Ok((mesh, None)),
        Err(MeshError::Topology {
            kind: TopologyError::NonQuadFace { .. },
            ..
        }) => {
            let polygon = BuildOptions {
                require_quads: false,
                orient: true,
            };
            let (poly, _) = Mesh::from_soup(&soup, &polygon)?;
            let input_faces = poly.num_faces();
            let input_non_quads = poly
                .faces()
                .filter(|&f| poly.face_vertices(f).count() != 4)
                .count();
            let convert_err = |source| TrainError::Convert {
                path: path.to_owned(),
                source: Box::new(source),
            };
            let pair = ConvertOptions {
                method: Method::Pair,
                target_edges: None,
                quadric: 0.0,
            };
            let (mut quad, _) = convert(&poly, &pair).map_err(convert_err)?;
            let mut steps = vec!["triangle pairing".to_owned()];
            if let Some(target) = train_edges.filter(|&t| t > 0) {
                for _ in 0..3 {
                    if quad.num_edges() * 2 >= target {
                        break;
                    }
                    quad = split_to_quads(&quad).map_err(|e| {
                        convert_err(quadmesh_ops::quadrangulate::ConvertError::Quadrangulate(e))
                    })?;
                    steps.push("a 1->4 split".to_owned());
                }
                if quad.num_edges() * 2 > target * 3 {
                    let simplify = ConvertOptions {
                        method: Method::Pair,
                        target_edges: Some(target),
                        quadric: 0.0,
                    };
                    quad = convert(&quad, &simplify).map_err(convert_err)?.0;
                    steps.push(format!("simplification to {target} edges"));
                }
            }
            let conversion = Conversion {
                input_faces,
                input_non_quads,
                steps: steps.join(", "),
                edges: quad.num_edges(),
            };
            Ok((quad, Some(conversion)))
        }
        Err(e) => Err(e.into()),
    }
}
