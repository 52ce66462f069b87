#!/usr/bin/env bash
# make-mission-pki.sh OUTPUT_DIR NAME... : the DDS Security material of one mission (Fast DDS built-in
# plugins PKI-DH, Access-Permissions, AES-GCM-GMAC), made with openssl.
#
#   OUTPUT_DIR/ca/identity_ca.pem    identity CA (signs every participant's certificate)
#   OUTPUT_DIR/ca/permissions_ca.pem permissions CA (signs governance and permissions, S/MIME)
#   OUTPUT_DIR/ca/*.key              the CAs' private keys (0600; keep them off the robots)
#   OUTPUT_DIR/governance.xml/.p7s   one governance for the mission: no unauthenticated participant,
#                                    join access control, discovery, liveliness, RTPS and every topic's
#                                    metadata and data encrypted, read and write access controlled
#   OUTPUT_DIR/NAME/cert.pem key.pem permissions.xml permissions.p7s   one identity per participant
#
# NAME is a participant's identity: robot_<id> (a robot), or any other name made of [A-Za-z0-9_-]
# (mothership, relay, earth, ...). Its certificate's subject is CN=NAME,O=Speleo. Permissions:
#   robot_<id>: publish the robot topics (keyframes, odometry, trajectories, status, change sets) only in
#               the DDS partition robot_<id>; subscribe to every topic in every partition. A robot can thus
#               not write into another robot's partition, and readers that take robot j's samples from
#               partition robot_j only (and check robot_id == j) never accept a sample under a stolen id.
#   other names: publish the mothership/relay topics (map products, relay hops) in the default partition;
#               subscribe to everything. They may not publish robot topics.
# Idempotent: existing CAs, keys and certificates are kept; the XML files are rewritten and re-signed only
# when their content changes. Environment: SPELEO_PKI_DAYS (certificate validity, default 3650).
set -euo pipefail

usage() { echo "usage: $0 OUTPUT_DIR NAME [NAME...]" >&2; exit 2; }
[[ $# -ge 2 ]] || usage
out=$1
shift
days=${SPELEO_PKI_DAYS:-3650}
for name in "$@"; do
  [[ $name =~ ^[A-Za-z0-9_-]+$ ]] || { echo "$0: bad participant name '$name' (use [A-Za-z0-9_-])" >&2; exit 2; }
done
command -v openssl >/dev/null || { echo "$0: openssl not found" >&2; exit 1; }
umask 077
mkdir -p "$out/ca"

# make_ca NAME: a self-signed ECDSA P-256 CA, kept when present.
make_ca() {
  local n=$1
  [[ -s $out/ca/$n.pem && -s $out/ca/$n.key ]] && return 0
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/ca/$n.key.tmp"
  openssl req -x509 -new -key "$out/ca/$n.key.tmp" -sha256 -days "$days" -subj "/O=Speleo/CN=Speleo $n" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,digitalSignature,keyCertSign,cRLSign" \
    -out "$out/ca/$n.pem.tmp"
  chmod 0600 "$out/ca/$n.key.tmp"
  chmod 0644 "$out/ca/$n.pem.tmp"
  mv "$out/ca/$n.key.tmp" "$out/ca/$n.key"
  mv "$out/ca/$n.pem.tmp" "$out/ca/$n.pem"
}

# sign_if_changed XML_TEXT TARGET_XML: writes the XML and its S/MIME signature (TARGET .p7s) when changed.
sign_if_changed() {
  local text=$1 xml=$2 p7s=${2%.xml}.p7s
  if [[ -s $xml && -s $p7s ]] && [[ "$(cat "$xml")" == "$text" ]]; then return 0; fi
  printf '%s\n' "$text" >"$xml.tmp"
  openssl smime -sign -in "$xml.tmp" -text -out "$p7s.tmp" -signer "$out/ca/permissions_ca.pem" \
    -inkey "$out/ca/permissions_ca.key"
  chmod 0644 "$xml.tmp" "$p7s.tmp"
  mv "$xml.tmp" "$xml"
  mv "$p7s.tmp" "$p7s"
}

make_ca identity_ca
make_ca permissions_ca
chmod 0755 "$out" "$out/ca"

governance=$(cat <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
)
sign_if_changed "$governance" "$out/governance.xml"

robot_topics="speleo/keyframes speleo/odometry speleo/trajectories speleo/robot_status speleo/og_changes speleo/octomap_changes"
service_topics="speleo/map_products speleo/relay_hop speleo/relay_hop/*"

topics_xml() {
  local t s=""
  for t in $1; do s+="<topic>$t</topic>"; done
  printf '%s' "$s"
}

for name in "$@"; do
  dir=$out/$name
  mkdir -p "$dir"
  chmod 0755 "$dir"
  subject="CN=$name,O=Speleo"
  if [[ ! -s $dir/cert.pem || ! -s $dir/key.pem ]]; then
    openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.pem.tmp"
    openssl req -new -key "$dir/key.pem.tmp" -subj "/O=Speleo/CN=$name" -out "$dir/req.csr"
    openssl x509 -req -in "$dir/req.csr" -CA "$out/ca/identity_ca.pem" -CAkey "$out/ca/identity_ca.key" \
      -CAcreateserial -days "$days" -sha256 -out "$dir/cert.pem.tmp" 2>/dev/null
    rm -f "$dir/req.csr"
    chmod 0600 "$dir/key.pem.tmp"
    chmod 0644 "$dir/cert.pem.tmp"
    mv "$dir/key.pem.tmp" "$dir/key.pem"
    mv "$dir/cert.pem.tmp" "$dir/cert.pem"
  fi
  # The grant's subject must match the certificate's subject as Fast DDS prints it.
  subject=$(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  if [[ $name =~ ^robot_[0-9]+$ ]]; then
    publish="<topics>$(topics_xml "$robot_topics")</topics><partitions><partition>$name</partition></partitions>"
  else
    publish="<topics>$(topics_xml "$service_topics")</topics>"
  fi
  permissions=$(cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$subject</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-12-31T23:59:59</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish>$publish</publish>
        <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
)
  sign_if_changed "$permissions" "$dir/permissions.xml"
done
echo "$out"
