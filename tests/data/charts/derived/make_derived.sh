#!/bin/sh
# Regenerates the derived fixtures in this folder from ../ZZ5ECHO1.000 with GDAL's command-line
# tools (gdal-bin). Run from this folder: sh make_derived.sh. The cells store their own file name
# (DSID_DSNM), so keep the names; compare cells by content (ogrinfo -al), not by hash.
set -e
export OGR_S57_OPTIONS=RETURN_PRIMITIVES=ON,RETURN_LINKAGES=ON,LNAM_REFS=ON
rm -f ZZ5ECHO2.000 ZZ5NODEP.000
# ZZ5ECHO2: ZZ5ECHO1 with the 5-10 m area as a dredged area (DRGARE, OBJL 46) and three point
# targets on new isolated nodes: UWTROC 1.8 m, WRECKS 9.5 m, OBSTRN 12.0 m (VALSOU).
ogr2ogr -f S57 ZZ5ECHO2.000 zz5echo2.vrt
# ZZ5NODEP: only the seabed areas and coverage of ZZ5ECHO1, no DEPARE or DRGARE.
ogr2ogr -f S57 ZZ5NODEP.000 ../ZZ5ECHO1.000 IsolatedNode ConnectedNode Edge SBDARE M_COVR
unset OGR_S57_OPTIONS
